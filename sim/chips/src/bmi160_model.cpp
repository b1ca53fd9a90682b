// SPDX-License-Identifier: MIT
// BMI160 register semantics (docs/driver-sources.md §1.7), written from the chip's side.
#include "quatd/sim/chips/bmi160_model.hpp"

#include <cmath>
#include <numbers>

namespace quatd::sim {
namespace {

constexpr double kG = 9.80665;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr std::uint8_t CHIP_ID = 0x00, PMU_STATUS = 0x03, DATA_GYR = 0x0C, DATA_ACC = 0x12,
                       TEMPERATURE_0 = 0x20, FIFO_LENGTH_0 = 0x22, FIFO_LENGTH_1 = 0x23,
                       ACC_CONF = 0x40, ACC_RANGE = 0x41, GYR_CONF = 0x42, GYR_RANGE = 0x43,
                       FIFO_CONFIG_0 = 0x46, FIFO_CONFIG_1 = 0x47, INT_EN_1 = 0x51,
                       INT_OUT_CTRL = 0x53, INT_MAP_1 = 0x56, CMD = 0x7E;

double accel_fs_g(std::uint8_t code) {
  switch (code & 0x0F) {
    case 0x05:
      return 4;
    case 0x08:
      return 8;
    case 0x0C:
      return 16;
    default:
      return 2;
  }
}

}  // namespace

Bmi160Model::Bmi160Model(const drivers::Clock& clock, SampleFeed feed, ModelParams params)
    : RegisterModel(clock, std::move(feed), params) {
  regs_ = Bmi160Model::reset_values();
}

std::array<std::uint8_t, 256> Bmi160Model::reset_values() const {
  std::array<std::uint8_t, 256> r{};
  r[CHIP_ID] = 0xD1;
  r[ACC_CONF] = 0x28;  // normal filter, 100 Hz
  r[ACC_RANGE] = 0x03;
  r[GYR_CONF] = 0x28;
  r[FIFO_CONFIG_0] = 0x80;
  r[FIFO_CONFIG_1] = 0x10;  // header mode
  return r;
}

std::int64_t Bmi160Model::nominal_period_ns() const {
  const std::int64_t now = clock_.now_ns();
  if (now < acc_normal_at_ || now < gyr_normal_at_) return 0;
  const int code = regs_[GYR_CONF] & 0x0F;
  if (code < 0x06 || code > 0x0D) return 0;
  return std::llround(1e9 / (100.0 * std::pow(2.0, code - 8)));
}

void Bmi160Model::fifo_frame(const drivers::Sample&, std::vector<std::uint8_t>& frame) {
  const std::uint8_t c = regs_[FIFO_CONFIG_1];
  if ((c & 0x10) || (c & 0xC0) != 0xC0) return;  // only headerless gyro + accel is modelled
  frame.insert(frame.end(), &regs_[DATA_GYR], &regs_[DATA_GYR] + 6);
  frame.insert(frame.end(), &regs_[DATA_ACC], &regs_[DATA_ACC] + 6);
}

void Bmi160Model::latch_data_registers(const drivers::Sample& s) {
  const double gyro_lsb = 32768.0 / (2000 >> std::min(regs_[GYR_RANGE] & 0x07, 4)) * kRadToDeg;
  const double accel_lsb = 32768.0 / accel_fs_g(regs_[ACC_RANGE]) / kG;
  put_le16(&regs_[DATA_GYR + 0], quantise(s.gyro.x, gyro_lsb));
  put_le16(&regs_[DATA_GYR + 2], quantise(s.gyro.y, gyro_lsb));
  put_le16(&regs_[DATA_GYR + 4], quantise(s.gyro.z, gyro_lsb));
  put_le16(&regs_[DATA_ACC + 0], quantise(s.accel.x, accel_lsb));
  put_le16(&regs_[DATA_ACC + 2], quantise(s.accel.y, accel_lsb));
  put_le16(&regs_[DATA_ACC + 4], quantise(s.accel.z, accel_lsb));
  put_le16(&regs_[TEMPERATURE_0], quantise(s.temp_c.value_or(23.0) - 23.0, 512.0));
}

bool Bmi160Model::data_ready_enabled() const {
  return (regs_[INT_EN_1] & 0x10) && (regs_[INT_MAP_1] & 0x80) && (regs_[INT_OUT_CTRL] & 0x08);
}

std::optional<std::uint8_t> Bmi160Model::on_read(std::uint8_t reg) {
  const std::int64_t now = clock_.now_ns();
  switch (reg) {
    case PMU_STATUS:
      return static_cast<std::uint8_t>((now >= acc_normal_at_ ? 0x10 : 0) |
                                       (now >= gyr_normal_at_ ? 0x04 : 0));
    case FIFO_LENGTH_0:
      return static_cast<std::uint8_t>(fifo_bytes() & 0xFF);
    case FIFO_LENGTH_1:
      return static_cast<std::uint8_t>((fifo_bytes() >> 8) & 0x07);
    case CMD:
      return 0;
    default:
      return std::nullopt;
  }
}

void Bmi160Model::on_write(std::uint8_t reg, std::uint8_t value) {
  if (reg != CMD) return;
  regs_[CMD] = 0;
  const std::int64_t now = clock_.now_ns();
  switch (value) {
    case 0xB6:  // soft reset: everything suspended again
      acc_normal_at_ = gyr_normal_at_ = kNever;
      begin_reset(1'000'000);
      break;
    case 0xB0:
      flush_fifo();
      break;
    case 0x11:
      acc_normal_at_ = now + 3'800'000;
      break;
    case 0x15:
      gyr_normal_at_ = now + 80'000'000;
      break;
    default:
      break;
  }
}

}  // namespace quatd::sim
