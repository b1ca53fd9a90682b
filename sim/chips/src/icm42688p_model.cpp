// SPDX-License-Identifier: MIT
// ICM-42688-P register semantics (docs/driver-sources.md §1.5), written from the chip's side.
#include "quatd/sim/chips/icm42688p_model.hpp"

#include <cmath>
#include <numbers>

namespace quatd::sim {
namespace {

constexpr double kG = 9.80665;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kGyroFs[8] = {2000, 1000, 500, 250, 125, 62.5, 31.25, 15.625};
constexpr double kAccelFs[4] = {16, 8, 4, 2};

constexpr std::uint8_t DEVICE_CONFIG = 0x11, FIFO_CONFIG = 0x16, TEMP_DATA1 = 0x1D,
                       ACCEL_DATA_X1 = 0x1F, GYRO_DATA_X1 = 0x25, INT_STATUS = 0x2D,
                       FIFO_COUNTH = 0x2E, FIFO_COUNTL = 0x2F, SIGNAL_PATH_RESET = 0x4B,
                       INTF_CONFIG0 = 0x4C, PWR_MGMT0 = 0x4E, GYRO_CONFIG0 = 0x4F,
                       ACCEL_CONFIG0 = 0x50, GYRO_ACCEL_CONFIG0 = 0x52, FIFO_CONFIG1 = 0x5F,
                       INT_CONFIG1 = 0x64, INT_SOURCE0 = 0x65, WHO_AM_I = 0x75, REG_BANK_SEL = 0x76;

double odr_hz(std::uint8_t code) {
  switch (code) {
    case 1:
      return 32000;
    case 2:
      return 16000;
    case 3:
      return 8000;
    case 4:
      return 4000;
    case 5:
      return 2000;
    case 6:
      return 1000;
    case 7:
      return 200;
    case 8:
      return 100;
    case 9:
      return 50;
    case 10:
      return 25;
    case 11:
      return 12.5;
    case 15:
      return 500;
    default:
      return 0;
  }
}

}  // namespace

Icm42688pModel::Icm42688pModel(const drivers::Clock& clock, SampleFeed feed, ModelParams params)
    : RegisterModel(clock, std::move(feed), params) {
  regs_ = Icm42688pModel::reset_values();
}

std::array<std::uint8_t, 256> Icm42688pModel::reset_values() const {
  std::array<std::uint8_t, 256> r{};
  r[WHO_AM_I] = 0x47;
  r[GYRO_CONFIG0] = 0x06;   // ±2000 dps, 1 kHz
  r[ACCEL_CONFIG0] = 0x06;  // ±16 g, 1 kHz
  r[GYRO_ACCEL_CONFIG0] = 0x11;
  r[INTF_CONFIG0] = 0x30;  // big-endian data and counts
  r[INT_CONFIG1] = 0x10;   // INT_ASYNC_RESET set (must be cleared by the host)
  r[INT_SOURCE0] = 0x10;   // RESET_DONE routed to INT1
  r[INT_STATUS] = 0x10;    // RESET_DONE_INT
  return r;
}

std::int64_t Icm42688pModel::nominal_period_ns() const {
  if (((regs_[PWR_MGMT0] >> 2) & 3) != 3) return 0;  // gyro not in low-noise mode
  const double hz = odr_hz(regs_[GYRO_CONFIG0] & 0x0F);
  return hz > 0 ? std::llround(1e9 / hz) : 0;
}

bool Icm42688pModel::fifo_stop_on_full() const {
  return (regs_[FIFO_CONFIG] >> 6) >= 2;
}

void Icm42688pModel::fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) {
  if ((regs_[FIFO_CONFIG] >> 6) == 0) return;        // bypass
  if ((regs_[FIFO_CONFIG1] & 0x03) != 0x03) return;  // only packet 3 is modelled
  std::uint8_t p[16];
  p[0] = 0x68;  // ACCEL | GYRO | ODR timestamp
  std::copy(&regs_[ACCEL_DATA_X1], &regs_[ACCEL_DATA_X1] + 6, p + 1);
  std::copy(&regs_[GYRO_DATA_X1], &regs_[GYRO_DATA_X1] + 6, p + 7);
  const double t = s.temp_c.value_or(25.0);
  p[13] = static_cast<std::uint8_t>(
      static_cast<std::int8_t>(std::clamp(std::round((t - 25.0) * 2.07), -128.0, 127.0)));
  const auto us = static_cast<std::uint16_t>((s.t_ns / 1000) & 0xFFFF);
  p[14] = static_cast<std::uint8_t>(us >> 8);
  p[15] = static_cast<std::uint8_t>(us & 0xFF);
  frame.insert(frame.end(), p, p + 16);
}

void Icm42688pModel::latch_data_registers(const drivers::Sample& s) {
  const double accel_lsb = 32768.0 / kAccelFs[(regs_[ACCEL_CONFIG0] >> 5) & 3] / kG;
  const double gyro_lsb = 32768.0 / kGyroFs[(regs_[GYRO_CONFIG0] >> 5) & 7] * kRadToDeg;
  const double t = s.temp_c.value_or(25.0);
  put_be16(&regs_[TEMP_DATA1], quantise(t - 25.0, 132.48));
  put_be16(&regs_[ACCEL_DATA_X1 + 0], quantise(s.accel.x, accel_lsb));
  put_be16(&regs_[ACCEL_DATA_X1 + 2], quantise(s.accel.y, accel_lsb));
  put_be16(&regs_[ACCEL_DATA_X1 + 4], quantise(s.accel.z, accel_lsb));
  put_be16(&regs_[GYRO_DATA_X1 + 0], quantise(s.gyro.x, gyro_lsb));
  put_be16(&regs_[GYRO_DATA_X1 + 2], quantise(s.gyro.y, gyro_lsb));
  put_be16(&regs_[GYRO_DATA_X1 + 4], quantise(s.gyro.z, gyro_lsb));
  regs_[INT_STATUS] |= 0x08;  // DATA_RDY_INT
}

bool Icm42688pModel::data_ready_enabled() const {
  return regs_[INT_SOURCE0] & 0x08;
}

std::optional<std::uint8_t> Icm42688pModel::on_read(std::uint8_t reg) {
  if ((regs_[REG_BANK_SEL] & 0x07) != 0 && reg != REG_BANK_SEL) return 0;  // other banks unmodelled
  switch (reg) {
    case INT_STATUS: {
      const std::uint8_t v = regs_[INT_STATUS];
      regs_[INT_STATUS] = 0;
      return v;
    }
    case FIFO_COUNTH:
      return static_cast<std::uint8_t>((fifo_bytes() >> 8) & 0xFF);
    case FIFO_COUNTL:
      return static_cast<std::uint8_t>(fifo_bytes() & 0xFF);
    default:
      return std::nullopt;
  }
}

void Icm42688pModel::on_write(std::uint8_t reg, std::uint8_t value) {
  if (reg == DEVICE_CONFIG && (value & 0x01)) {
    begin_reset(1'000'000);  // soft reset: 1 ms
  } else if (reg == SIGNAL_PATH_RESET) {
    if (value & 0x02) flush_fifo();  // FIFO_FLUSH
    regs_[SIGNAL_PATH_RESET] = 0;
  }
}

void Icm42688pModel::on_fifo_overflow() {
  regs_[INT_STATUS] |= 0x02;
}

}  // namespace quatd::sim
