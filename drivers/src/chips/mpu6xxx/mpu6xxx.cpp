// SPDX-License-Identifier: MIT
// MPU-6050/6500/9250 driver. FIFO frames are accel, temperature, gyro (14 bytes, big-endian).
// Overflow: both the 6050 (which overwrites the oldest bytes, breaking frame alignment) and the
// 6500 family in stop-on-full mode are reset when the count cannot take another frame or is not
// a whole number of frames (kernel resets at size − 3 frames, PX4 at size: docs/driver-sources.md
// §1.2). The AK8963 of the 9250 is read through the I2C bypass at its own 100 Hz; its reading goes
// with the newest IMU sample of the read that found it ready.
#include "quatd/drivers/chips/mpu6xxx/mpu6xxx.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "quatd/drivers/chips/mpu6xxx/ak8963_registers.hpp"
#include "quatd/drivers/i2c/option_choice.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::chips {

using namespace mpu6xxx;

namespace {

constexpr double kG = 9.80665;
constexpr int kGyroRanges[4] = {250, 500, 1000, 2000};
constexpr int kAccelRanges[4] = {2, 4, 8, 16};
constexpr std::int64_t kMagPeriodNs = 10'000'000;  // continuous mode 2: 100 Hz

// The default table must wake the chip, enable the FIFO and leave I2C_IF_DIS clear.
static_assert(mpu6xxx_configuration(Mpu6xxxSettings{}).find(reg::USER_CTRL)->clear &
              USER_CTRL_I2C_IF_DIS);
static_assert(mpu6xxx_configuration(Mpu6xxxSettings{}).find(reg::PWR_MGMT_1)->set ==
              PWR_MGMT_1_CLKSEL_PLL);

std::int16_t be16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] << 8 | p[1]));
}
std::int16_t le16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[1] << 8 | p[0]));
}

}  // namespace

Mpu6xxxSettings mpu6xxx_settings(const i2c::ChipIdentity& id, const i2c::ChipOptions& o) {
  Mpu6xxxSettings s;
  s.mpu6500_family = id.who_am_i != WHO_AM_I_MPU6050;
  s.gyro_fs_sel = i2c::choose_option(kGyroRanges, o.gyro_range_dps, "gyro_range", id.part);
  s.accel_fs_sel = i2c::choose_option(kAccelRanges, o.accel_range_g, "accel_range", id.part);
  const double requested = o.rate_hz > 0.0 ? o.rate_hz : 1000.0;
  if (requested > INTERNAL_RATE_DLPF_HZ || requested < INTERNAL_RATE_DLPF_HZ / 256.0) {
    throw UriError(
        fmt::format("option rate={} is not supported by the {} through its FIFO (3.9 .. 1000 Hz)",
                    requested, id.part));
  }
  const long div = std::lround(INTERNAL_RATE_DLPF_HZ / requested) - 1;
  s.smplrt_div = static_cast<std::uint8_t>(std::clamp(div, 0L, 255L));
  const double rate = INTERNAL_RATE_DLPF_HZ / (1.0 + s.smplrt_div);
  const auto& bw = s.mpu6500_family ? kMpu6500GyroBandwidthHz : kMpu6050GyroBandwidthHz;
  // The widest DLPF bandwidth not above the request (default: not above Nyquist). Codes 0 and 7
  // switch the internal rate to 8 kHz and are not used.
  const double want = o.lpf_hz > 0 ? o.lpf_hz : rate / 2.0;
  s.dlpf_cfg = 6;
  for (std::uint8_t c = 1; c <= 6; ++c) {
    if (bw[c] <= want) {
      s.dlpf_cfg = c;
      break;
    }
  }
  const bool has_mag = id.who_am_i == WHO_AM_I_MPU9250 || id.who_am_i == WHO_AM_I_MPU9255;
  s.bypass = has_mag && o.mag;
  s.data_ready = o.data_ready;
  return s;
}

Mpu6xxx::Mpu6xxx(std::unique_ptr<RegisterBus> bus, const i2c::ChipIdentity& id, I2cAdapter& adapter,
                 const i2c::ChipOptions& options, std::shared_ptr<spdlog::logger> logger)
    : ChipDriver(std::move(bus), std::move(logger)),
      id_(id),
      settings_(mpu6xxx_settings(id, options)),
      table_(mpu6xxx_configuration(settings_)) {
  fifo_size_ = settings_.mpu6500_family ? FIFO_SIZE_MPU6500 : FIFO_SIZE_MPU6050;
  // Full scale / 32768 per LSB (LNX-MPU ✔).
  gyro_scale_ = kGyroRanges[settings_.gyro_fs_sel] / 32768.0 * std::numbers::pi / 180.0;
  accel_scale_ = kAccelRanges[settings_.accel_fs_sel] / 32768.0 * kG;
  temp_sensitivity_ =
      settings_.mpu6500_family ? TEMP_SENSITIVITY_MPU6500 : TEMP_SENSITIVITY_MPU6050;
  temp_offset_ = settings_.mpu6500_family ? TEMP_OFFSET_MPU6500 : TEMP_OFFSET_MPU6050;
  if (settings_.bypass) {
    auto m = adapter.device(ak8963::I2C_ADDRESS);
    if (m) mag_bus_ = std::move(*m);
  }
}

std::int64_t Mpu6xxx::nominal_period_ns() const {
  return std::llround(1e9 * (1.0 + settings_.smplrt_div) / INTERNAL_RATE_DLPF_HZ);
}

void Mpu6xxx::extra_counters(std::vector<Counter>& out) const {
  if (settings_.bypass) {
    out.push_back({"mag_errors", mag_errors_});
    out.push_back({"mag_overflow", mag_overflow_});
  }
}

Result<void> Mpu6xxx::start_reset() {
  mag_active_ = false;
  return bus_.write_u8(reg::PWR_MGMT_1, PWR_MGMT_1_H_RESET);
}

std::int64_t Mpu6xxx::reset_wait_ns() const {
  return RESET_WAIT_NS;
}

Result<bool> Mpu6xxx::reset_complete() {
  auto id = check_identity(reg::WHO_AM_I, id_.who_am_i);
  if (!id || !*id) return id;
  auto pwr = bus_.read_u8(reg::PWR_MGMT_1);
  if (!pwr) return tl::unexpected(pwr.error());
  return (*pwr & PWR_MGMT_1_H_RESET) == 0;
}

std::span<const i2c::RegisterSetting> Mpu6xxx::configuration() const {
  return table_.view();
}

Result<void> Mpu6xxx::discard_fifo() {
  mark_gap();
  return bus_.write_u8(reg::USER_CTRL, static_cast<std::uint8_t>(table_.find(reg::USER_CTRL)->set |
                                                                 USER_CTRL_FIFO_RST));
}

Result<std::int64_t> Mpu6xxx::start_streaming(std::int64_t now_ns) {
  if (auto r = discard_fifo(); !r) return tl::unexpected(r.error());
  if (mag_bus_) {
    start_magnetometer();
    next_mag_ns_ = now_ns + kMagPeriodNs;
  }
  // Gyro start-up: the kernel waits 60 ms (6050) / 70 ms (6500 family) (LNX-MPU ✔).
  return settings_.mpu6500_family ? 70'000'000 : 60'000'000;
}

void Mpu6xxx::start_magnetometer() {
  using namespace ak8963;  // NOLINT: this function speaks AK8963 only
  mag_active_ = false;
  RegisterBus& m = *mag_bus_;
  auto wia = m.read_u8(ak8963::reg::WIA);
  if (!wia || *wia != WIA_VALUE) {
    ++mag_errors_;
    logger_->warn(
        "{} on {}: AK8963 magnetometer not found at 0x0C ({}); continuing without it", part(),
        bus_.describe(),
        wia ? fmt::format("WIA reads 0x{:02X}, expected 0x48", *wia) : wia.error().message());
    return;
  }
  // Power-down → fuse ROM → read ASA → power-down → continuous 100 Hz, 16-bit (LNX-MPU ✔). The
  // datasheet's 100 µs between mode changes is covered by the transfer in between (≥ 75 µs at
  // 400 kHz) ◐.
  std::uint8_t asa[3] = {128, 128, 128};
  bool ok = m.write_u8(ak8963::reg::CNTL1, CNTL1_MODE_POWER_DOWN).has_value() &&
            m.write_u8(ak8963::reg::CNTL1, CNTL1_MODE_FUSE_ROM).has_value() &&
            m.read(ak8963::reg::ASAX, std::span<std::uint8_t>(asa, 3)).has_value() &&
            m.write_u8(ak8963::reg::CNTL1, CNTL1_MODE_POWER_DOWN).has_value() &&
            m.read_u8(ak8963::reg::WIA).has_value() &&
            m.write_u8(ak8963::reg::CNTL1, CNTL1_BIT_16 | CNTL1_MODE_CONTINUOUS_100HZ).has_value();
  if (!ok) {
    ++mag_errors_;
    logger_->warn("{} on {}: AK8963 set-up failed; continuing without it", part(), bus_.describe());
    return;
  }
  for (int i = 0; i < 3; ++i)
    mag_adjust_[i] = 1.0 + (asa[i] - 128.0) / 256.0;
  mag_active_ = true;
}

void Mpu6xxx::read_magnetometer(std::int64_t now_ns, std::vector<Sample>& out,
                                std::size_t first_new) {
  using namespace ak8963;  // NOLINT: this function speaks AK8963 only
  if (!mag_active_ || now_ns < next_mag_ns_ || out.size() == first_new) return;
  next_mag_ns_ = now_ns + kMagPeriodNs;
  // ST1, HXL..HZH, ST2 in one burst: reading ST2 releases the data registers.
  std::uint8_t b[8];
  if (auto r = mag_bus_->read(ak8963::reg::ST1, b); !r) {
    ++mag_errors_;
    return;
  }
  if (!(b[0] & ST1_DRDY)) return;
  if (b[7] & ST2_HOFL) {
    ++mag_overflow_;
    return;
  }
  const double hx = le16(b + 1) * SENSITIVITY_UT_PER_LSB * mag_adjust_[0];
  const double hy = le16(b + 3) * SENSITIVITY_UT_PER_LSB * mag_adjust_[1];
  const double hz = le16(b + 5) * SENSITIVITY_UT_PER_LSB * mag_adjust_[2];
  // AK8963 axes in the IMU frame: x_imu = y_mag, y_imu = x_mag, z_imu = −z_mag (LNX-MPU ✔).
  out.back().mag = fusion::Vec3{hy, hx, -hz};
}

Result<void> Mpu6xxx::read_fifo(std::int64_t now_ns, std::vector<Sample>& out) {
  std::uint8_t c[2];
  if (auto r = bus_.read(reg::FIFO_COUNTH, c); !r) return r;
  const std::size_t count = static_cast<std::size_t>(c[0] << 8 | c[1]) & 0x1FFF;
  if (count + FIFO_FRAME_BYTES > fifo_size_ || count % FIFO_FRAME_BYTES != 0) {
    count_fifo_overflow();
    logger_->warn("{} on {}: FIFO overflow ({} bytes); resetting the FIFO", part(), bus_.describe(),
                  count);
    return discard_fifo();
  }
  const std::size_t frames = count / FIFO_FRAME_BYTES;
  if (frames == 0) {
    count_fifo_empty();
    return {};
  }
  buf_.resize(frames * FIFO_FRAME_BYTES);
  if (auto r = bus_.read(reg::FIFO_R_W, buf_); !r) return r;
  const std::size_t first_new = out.size();
  for (std::size_t f = 0; f < frames; ++f) {
    const std::uint8_t* p = buf_.data() + f * FIFO_FRAME_BYTES;
    Sample s;
    s.accel = {be16(p) * accel_scale_, be16(p + 2) * accel_scale_, be16(p + 4) * accel_scale_};
    s.temp_c = be16(p + 6) / temp_sensitivity_ + temp_offset_;
    s.gyro = {be16(p + 8) * gyro_scale_, be16(p + 10) * gyro_scale_, be16(p + 12) * gyro_scale_};
    bool saturated = false;
    for (int i = 0; i < 3; ++i) {
      const std::int16_t a = be16(p + 2 * i), g = be16(p + 8 + 2 * i);
      saturated = saturated || a == INT16_MAX || a == INT16_MIN || g == INT16_MAX || g == INT16_MIN;
    }
    if (saturated) s.flags |= kSampleSaturated;
    emit(s, out);
  }
  read_magnetometer(now_ns, out, first_new);
  return {};
}

}  // namespace quatd::drivers::chips
