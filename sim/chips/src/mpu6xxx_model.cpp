// SPDX-License-Identifier: MIT
// MPU-6xxx and AK8963 register semantics, from the same facts the driver uses
// (docs/driver-sources.md §1.2, §1.3) but written from the chip's side: what each register does
// when written and read.
#include "quatd/sim/chips/mpu6xxx_model.hpp"

#include <cmath>
#include <numbers>

namespace quatd::sim {
namespace {

constexpr double kG = 9.80665;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr std::uint8_t kWhoAmI[3] = {0x68, 0x70, 0x71};

// Register numbers (MPU register map).
constexpr std::uint8_t SMPLRT_DIV = 0x19, CONFIG = 0x1A, GYRO_CONFIG = 0x1B, ACCEL_CONFIG = 0x1C,
                       FIFO_EN = 0x23, INT_PIN_CFG = 0x37, INT_ENABLE = 0x38, INT_STATUS = 0x3A,
                       ACCEL_XOUT_H = 0x3B, SIGNAL_PATH_RESET = 0x68, USER_CTRL = 0x6A,
                       PWR_MGMT_1 = 0x6B, FIFO_COUNTH = 0x72, FIFO_COUNTL = 0x73, WHO_AM_I = 0x75;

}  // namespace

// --- AK8963 ----------------------------------------------------------------------------------

Ak8963Model::Ak8963Model(const drivers::Clock& clock, SampleFeed feed, const Mpu6xxxModel& host,
                         ModelParams params)
    : RegisterModel(clock, std::move(feed), params), host_(host) {
  regs_ = Ak8963Model::reset_values();
}

std::array<std::uint8_t, 256> Ak8963Model::reset_values() const {
  std::array<std::uint8_t, 256> r{};
  r[0x00] = 0x48;  // WIA
  r[0x01] = 0x9A;  // INFO
  return r;
}

std::int64_t Ak8963Model::nominal_period_ns() const {
  switch (regs_[0x0A] & 0x0F) {
    case 0x02:
      return 125'000'000;  // continuous 1: 8 Hz
    case 0x06:
      return 10'000'000;  // continuous 2: 100 Hz
    default:
      return 0;
  }
}

void Ak8963Model::latch_data_registers(const drivers::Sample& s) {
  const fusion::Vec3 m = s.mag.value_or(fusion::Vec3{});
  // IMU frame → AK8963 frame (inverse of x_imu = y_mag, y_imu = x_mag, z_imu = −z_mag).
  const double chip[3] = {m.y, m.x, -m.z};
  const bool bit16 = regs_[0x0A] & 0x10;
  const double ut_per_lsb = bit16 ? 0.15 : 0.6;
  const double limit = bit16 ? 32760.0 : 8190.0;
  bool overflow = false;
  for (int i = 0; i < 3; ++i) {
    const double adj = 1.0 + (asa[i] - 128.0) / 256.0;
    const double raw = std::round(chip[i] / (ut_per_lsb * adj));
    // Datasheet measurement range ±4912 µT: beyond it HOFL is set.
    overflow = overflow || std::abs(chip[i]) > 4912.0;
    put_le16(&regs_[0x03 + 2 * i], static_cast<std::int16_t>(std::clamp(raw, -limit, limit)));
  }
  if (regs_[0x02] & 0x01) regs_[0x02] |= 0x02;  // DOR: the previous reading was never released
  regs_[0x02] |= 0x01;                          // DRDY
  regs_[0x09] = static_cast<std::uint8_t>((bit16 ? 0x10 : 0) | (overflow ? 0x08 : 0));
}

std::optional<std::uint8_t> Ak8963Model::on_read(std::uint8_t reg) {
  if (reg >= 0x10 && reg <= 0x12) {
    return (regs_[0x0A] & 0x0F) == 0x0F ? asa[reg - 0x10] : 0;  // fuse ROM mode only
  }
  if (reg == 0x09) {
    const std::uint8_t v = regs_[0x09];
    regs_[0x02] = 0;  // reading ST2 releases the data and clears DRDY/DOR
    return v;
  }
  return std::nullopt;
}

void Ak8963Model::on_write(std::uint8_t reg, std::uint8_t value) {
  if (reg == 0x0B && (value & 0x01)) begin_reset(100'000);
}

bool Ak8963Model::reachable() const {
  return host_.bypass_enabled();
}

// --- MPU-6xxx --------------------------------------------------------------------------------

Mpu6xxxModel::Mpu6xxxModel(MpuVariant variant, const drivers::Clock& clock, SampleFeed feed,
                           ModelParams params, SampleFeed mag_feed)
    : RegisterModel(clock, feed, params), variant_(variant) {
  regs_ = Mpu6xxxModel::reset_values();
  if (variant_ == MpuVariant::kMpu9250) {
    ModelParams mag_params;  // its own oscillator: only the history setting is shared
    mag_params.keep_history = params.keep_history;
    mag_ = std::make_unique<Ak8963Model>(clock, mag_feed ? std::move(mag_feed) : std::move(feed),
                                         *this, mag_params);
  }
}

Mpu6xxxModel::~Mpu6xxxModel() = default;

bool Mpu6xxxModel::bypass_enabled() const noexcept {
  return (regs_[INT_PIN_CFG] & 0x02) && !(regs_[USER_CTRL] & 0x20);
}

std::array<std::uint8_t, 256> Mpu6xxxModel::reset_values() const {
  std::array<std::uint8_t, 256> r{};
  r[WHO_AM_I] = kWhoAmI[static_cast<int>(variant_)];
  // 6050 wakes up asleep (0x40); the 6500 family reads 0x01 after reset (PX4-6500 ✔).
  r[PWR_MGMT_1] = variant_ == MpuVariant::kMpu6050 ? 0x40 : 0x01;
  return r;
}

std::int64_t Mpu6xxxModel::nominal_period_ns() const {
  if (regs_[PWR_MGMT_1] & 0x40) return 0;  // SLEEP
  const std::uint8_t dlpf = regs_[CONFIG] & 0x07;
  const double internal_hz = (dlpf >= 1 && dlpf <= 6) ? 1000.0 : 8000.0;
  return std::llround(1e9 * (1.0 + regs_[SMPLRT_DIV]) / internal_hz);
}

std::size_t Mpu6xxxModel::fifo_capacity() const {
  return variant_ == MpuVariant::kMpu6050 ? 1024 : 512;
}

bool Mpu6xxxModel::fifo_stop_on_full() const {
  return variant_ != MpuVariant::kMpu6050 && (regs_[CONFIG] & 0x40);
}

void Mpu6xxxModel::encode(const drivers::Sample& s, std::uint8_t* p) const {
  const int afs = (regs_[ACCEL_CONFIG] >> 3) & 3;
  const int gfs = (regs_[GYRO_CONFIG] >> 3) & 3;
  const double accel_lsb = 32768.0 / (2 << afs) / kG;          // per m/s²
  const double gyro_lsb = 32768.0 / (250 << gfs) * kRadToDeg;  // per rad/s
  const bool is6050 = variant_ == MpuVariant::kMpu6050;
  const double t = s.temp_c.value_or(25.0);
  const double temp_raw = is6050 ? (t - 36.53) * 340.0 : (t - 21.0) * 333.87;
  put_be16(p + 0, quantise(s.accel.x, accel_lsb));
  put_be16(p + 2, quantise(s.accel.y, accel_lsb));
  put_be16(p + 4, quantise(s.accel.z, accel_lsb));
  put_be16(p + 6, quantise(temp_raw, 1.0));
  put_be16(p + 8, quantise(s.gyro.x, gyro_lsb));
  put_be16(p + 10, quantise(s.gyro.y, gyro_lsb));
  put_be16(p + 12, quantise(s.gyro.z, gyro_lsb));
}

void Mpu6xxxModel::fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) {
  if (!(regs_[USER_CTRL] & 0x40)) return;  // FIFO disabled
  std::uint8_t d[14];
  encode(s, d);
  const std::uint8_t en = regs_[FIFO_EN];
  // Register order: accel, temperature, gyro x, y, z.
  if (en & 0x08) frame.insert(frame.end(), d, d + 6);
  if (en & 0x80) frame.insert(frame.end(), d + 6, d + 8);
  if (en & 0x40) frame.insert(frame.end(), d + 8, d + 10);
  if (en & 0x20) frame.insert(frame.end(), d + 10, d + 12);
  if (en & 0x10) frame.insert(frame.end(), d + 12, d + 14);
}

void Mpu6xxxModel::latch_data_registers(const drivers::Sample& s) {
  encode(s, &regs_[ACCEL_XOUT_H]);
  regs_[INT_STATUS] |= 0x01;  // DATA_RDY_INT
}

bool Mpu6xxxModel::data_ready_enabled() const {
  return regs_[INT_ENABLE] & 0x01;
}

std::optional<std::uint8_t> Mpu6xxxModel::on_read(std::uint8_t reg) {
  switch (reg) {
    case FIFO_COUNTH:
      return static_cast<std::uint8_t>((fifo_bytes() >> 8) & 0x1F);
    case FIFO_COUNTL:
      return static_cast<std::uint8_t>(fifo_bytes() & 0xFF);
    case INT_STATUS: {
      const std::uint8_t v = regs_[INT_STATUS];
      regs_[INT_STATUS] = 0;  // cleared by reading
      return v;
    }
    default:
      return std::nullopt;
  }
}

void Mpu6xxxModel::on_write(std::uint8_t reg, std::uint8_t value) {
  if (reg == PWR_MGMT_1 && (value & 0x80)) {
    begin_reset(100'000'000);  // H_RESET: back after ~100 ms
  } else if (reg == USER_CTRL) {
    if (value & 0x04) flush_fifo();                               // FIFO_RST
    regs_[USER_CTRL] = static_cast<std::uint8_t>(value & ~0x07);  // reset bits self-clear
  } else if (reg == SIGNAL_PATH_RESET) {
    regs_[SIGNAL_PATH_RESET] = 0;
  }
}

void Mpu6xxxModel::on_fifo_overflow() {
  regs_[INT_STATUS] |= 0x10;
}

}  // namespace quatd::sim
