// SPDX-License-Identifier: MIT
// LSM6DS3 / LSM6DSL register semantics (docs/driver-sources.md §1.6; ST lsm6ds3_reg.h, Linux
// st_lsm6dsx), written from the chip's side. Only undecimated data sets are modelled (one gyro
// and/or one accel set per sample); other decimation factors put nothing into the FIFO. The
// FIFO-threshold interrupt rises when a sample lifts the level from below the threshold to at or
// above it.
#include "quatd/sim/chips/lsm6ds3_model.hpp"

#include "quatd/sim/chips/st_lsm6dsx_outputs.hpp"

namespace quatd::sim {
namespace {

using st_lsm6dsx::CTRL3_C;
using st_lsm6dsx::OUTX_L_A;
using st_lsm6dsx::OUTX_L_G;
constexpr std::uint8_t FIFO_CTRL1 = 0x06, FIFO_CTRL2 = 0x07, FIFO_CTRL3 = 0x08, FIFO_CTRL5 = 0x0A,
                       INT1_CTRL = 0x0D, WHO_AM_I = 0x0F, CTRL9_XL = 0x18, CTRL10_C = 0x19,
                       FIFO_STATUS1 = 0x3A, FIFO_STATUS2 = 0x3B, FIFO_STATUS3 = 0x3C,
                       FIFO_STATUS4 = 0x3D;

}  // namespace

Lsm6ds3Model::Lsm6ds3Model(Lsm6ds3Variant variant, const drivers::Clock& clock, SampleFeed feed,
                           ModelParams params)
    : RegisterModel(clock, std::move(feed), params), variant_(variant) {
  regs_ = Lsm6ds3Model::reset_values();
}

std::array<std::uint8_t, 256> Lsm6ds3Model::reset_values() const {
  std::array<std::uint8_t, 256> r{};
  r[WHO_AM_I] = variant_ == Lsm6ds3Variant::kLsm6ds3 ? 0x69 : 0x6A;
  r[CTRL3_C] = 0x04;   // IF_INC
  r[CTRL9_XL] = 0x38;  // accel axes enabled
  r[CTRL10_C] = 0x38;  // gyro axes enabled
  return r;
}

std::int64_t Lsm6ds3Model::nominal_period_ns() const {
  return st_lsm6dsx::nominal_period_ns(regs_);
}

std::size_t Lsm6ds3Model::fifo_capacity() const {
  const std::size_t bytes = variant_ == Lsm6ds3Variant::kLsm6ds3 ? 8190 : 4092;
  const std::size_t frame = frame_bytes();
  return frame == 0 ? bytes : bytes / frame * frame;
}

std::size_t Lsm6ds3Model::frame_bytes() const {
  const int gyro = (regs_[FIFO_CTRL3] >> 3) & 7;
  const int accel = regs_[FIFO_CTRL3] & 7;
  return (gyro == 1 ? 6u : 0u) + (accel == 1 ? 6u : 0u);
}

std::size_t Lsm6ds3Model::threshold_words() const {
  return static_cast<std::size_t>((regs_[FIFO_CTRL2] & 0x0F) << 8 | regs_[FIFO_CTRL1]);
}

void Lsm6ds3Model::fifo_frame(const drivers::Sample&, std::vector<std::uint8_t>& frame) {
  if ((regs_[FIFO_CTRL5] & 0x07) == 0 || (regs_[FIFO_CTRL5] >> 3) == 0) return;  // bypass / off
  // The pattern: the gyro data set first, then the accel data set.
  if (((regs_[FIFO_CTRL3] >> 3) & 7) == 1) {
    frame.insert(frame.end(), &regs_[OUTX_L_G], &regs_[OUTX_L_G] + 6);
  }
  if ((regs_[FIFO_CTRL3] & 7) == 1) {
    frame.insert(frame.end(), &regs_[OUTX_L_A], &regs_[OUTX_L_A] + 6);
  }
}

void Lsm6ds3Model::latch_data_registers(const drivers::Sample& s) {
  st_lsm6dsx::latch_outputs(regs_, s, variant_ == Lsm6ds3Variant::kLsm6ds3 ? 16.0 : 256.0);
}

bool Lsm6ds3Model::data_ready_enabled() const {
  // Called right after a sample entered the FIFO: an edge only when it crossed the threshold.
  if (!(regs_[INT1_CTRL] & 0x08) || frame_bytes() == 0) return false;
  const std::size_t words = fifo_bytes() / 2;
  const std::size_t before = words >= frame_bytes() / 2 ? words - frame_bytes() / 2 : 0;
  const std::size_t th = threshold_words();
  return words >= th && before < th;
}

void Lsm6ds3Model::skip_fifo_words(std::size_t words) {
  tick();
  for (std::size_t i = 0; i < 2 * words; ++i)
    pop_fifo_byte();
}

std::optional<std::uint8_t> Lsm6ds3Model::on_read(std::uint8_t reg) {
  const std::size_t words = fifo_bytes() / 2;
  const std::size_t frame = frame_bytes();
  const std::uint8_t high_mask = variant_ == Lsm6ds3Variant::kLsm6ds3 ? 0x0F : 0x07;
  // Whole frames are stored, so the read position inside the pattern follows from the count.
  const std::size_t pattern = frame == 0 ? 0 : ((frame - fifo_bytes() % frame) % frame) / 2;
  switch (reg) {
    case FIFO_STATUS1:
      return static_cast<std::uint8_t>(words & 0xFF);
    case FIFO_STATUS2: {
      std::uint8_t v = static_cast<std::uint8_t>((words >> 8) & high_mask);
      if (words == 0) v |= 0x10;                                            // FIFO_EMPTY
      if (frame != 0 && fifo_bytes() + frame > fifo_capacity()) v |= 0x20;  // FIFO_FULL
      if (overrun_) v |= 0x40;                                              // OVER_RUN
      if (words >= threshold_words()) v |= 0x80;                            // FTH
      return v;
    }
    case FIFO_STATUS3:
      return static_cast<std::uint8_t>(pattern & 0xFF);
    case FIFO_STATUS4:
      return static_cast<std::uint8_t>((pattern >> 8) & 0x03);
    default:
      return std::nullopt;
  }
}

void Lsm6ds3Model::on_write(std::uint8_t reg, std::uint8_t value) {
  if (reg == CTRL3_C && (value & 0x01)) {
    begin_reset(100'000);  // SW_RESET: ~50 µs
    overrun_ = false;
  } else if (reg == FIFO_CTRL5 && (value & 0x07) == 0) {
    flush_fifo();  // bypass mode empties the FIFO
    overrun_ = false;
  }
}

}  // namespace quatd::sim
