// SPDX-License-Identifier: MIT
// LSM6DSOX register semantics (docs/driver-sources.md §1.6), written from the chip's side.
#include "quatd/sim/chips/lsm6dsox_model.hpp"

#include "quatd/sim/chips/st_lsm6dsx_outputs.hpp"

namespace quatd::sim {
namespace {

using st_lsm6dsx::CTRL3_C;
using st_lsm6dsx::OUTX_L_A;
using st_lsm6dsx::OUTX_L_G;
constexpr std::uint8_t FIFO_CTRL3 = 0x09, FIFO_CTRL4 = 0x0A, INT1_CTRL = 0x0D, WHO_AM_I = 0x0F,
                       FIFO_STATUS1 = 0x3A, FIFO_STATUS2 = 0x3B;

}  // namespace

Lsm6dsoxModel::Lsm6dsoxModel(const drivers::Clock& clock, SampleFeed feed, ModelParams params)
    : RegisterModel(clock, std::move(feed), params) {
  regs_ = Lsm6dsoxModel::reset_values();
}

std::array<std::uint8_t, 256> Lsm6dsoxModel::reset_values() const {
  std::array<std::uint8_t, 256> r{};
  r[WHO_AM_I] = 0x6C;
  r[CTRL3_C] = 0x04;  // IF_INC
  return r;
}

std::int64_t Lsm6dsoxModel::nominal_period_ns() const {
  return st_lsm6dsx::nominal_period_ns(regs_);
}

void Lsm6dsoxModel::fifo_frame(const drivers::Sample&, std::vector<std::uint8_t>& frame) {
  if ((regs_[FIFO_CTRL4] & 0x07) == 0) return;  // bypass
  if ((regs_[FIFO_CTRL3] & 0x0F) == 0 || (regs_[FIFO_CTRL3] >> 4) == 0) return;
  // Tag: sensor [7:3], a 2-bit rolling counter [2:1]; parity bit left 0 (not checked).
  const auto cnt = static_cast<std::uint8_t>((tag_count_++ & 3) << 1);
  frame.push_back(static_cast<std::uint8_t>(0x01 << 3 | cnt));
  frame.insert(frame.end(), &regs_[OUTX_L_G], &regs_[OUTX_L_G] + 6);
  frame.push_back(static_cast<std::uint8_t>(0x02 << 3 | cnt));
  frame.insert(frame.end(), &regs_[OUTX_L_A], &regs_[OUTX_L_A] + 6);
}

void Lsm6dsoxModel::latch_data_registers(const drivers::Sample& s) {
  st_lsm6dsx::latch_outputs(regs_, s, 256.0);
}

bool Lsm6dsoxModel::data_ready_enabled() const {
  return regs_[INT1_CTRL] & 0x02;
}

std::optional<std::uint8_t> Lsm6dsoxModel::on_read(std::uint8_t reg) {
  const std::size_t words = fifo_bytes() / 7;
  switch (reg) {
    case FIFO_STATUS1:
      return static_cast<std::uint8_t>(words & 0xFF);
    case FIFO_STATUS2:
      return static_cast<std::uint8_t>(((words >> 8) & 0x03) | (overrun_ ? 0x48 : 0));
    default:
      return std::nullopt;
  }
}

void Lsm6dsoxModel::on_write(std::uint8_t reg, std::uint8_t value) {
  if (reg == CTRL3_C && (value & 0x01)) {
    begin_reset(100'000);  // SW_RESET: ~50 µs
    overrun_ = false;
  } else if (reg == FIFO_CTRL4 && (value & 0x07) == 0) {
    flush_fifo();  // bypass mode empties the FIFO
    overrun_ = false;
  }
}

}  // namespace quatd::sim
