// SPDX-License-Identifier: MIT
// The model runs lazily: every bus access first produces the samples due since the last one, at
// the true period (nominal / (1 + rate_error)), so a test that moves a ManualClock sees exactly
// the FIFO a real chip would hold. A configuration change of the period restarts the phase.
#include "quatd/sim/chips/register_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "quatd/sim/chips/fake_data_ready_line.hpp"

namespace quatd::sim {

SampleFeed replay_feed(std::vector<drivers::Sample> samples) {
  auto next = std::make_shared<std::size_t>(0);
  auto data = std::make_shared<std::vector<drivers::Sample>>(std::move(samples));
  return [next, data](std::int64_t t_ns) {
    drivers::Sample s =
        data->empty() ? drivers::Sample{} : (*data)[std::min(*next, data->size() - 1)];
    ++*next;
    s.t_ns = t_ns;
    return s;
  };
}

std::int16_t quantise(double value, double lsb_per_unit) noexcept {
  const double raw = std::round(value * lsb_per_unit);
  return static_cast<std::int16_t>(std::clamp(raw, -32768.0, 32767.0));
}

void put_be16(std::uint8_t* p, std::int16_t v) noexcept {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u >> 8);
  p[1] = static_cast<std::uint8_t>(u & 0xFF);
}

void put_le16(std::uint8_t* p, std::int16_t v) noexcept {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u & 0xFF);
  p[1] = static_cast<std::uint8_t>(u >> 8);
}

RegisterModel::RegisterModel(const drivers::Clock& clock, SampleFeed feed, ModelParams params)
    : clock_(clock), feed_(std::move(feed)), params_(params) {}

RegisterModel::~RegisterModel() = default;

double RegisterModel::true_period_ns() const {
  const std::int64_t p = nominal_period_ns();
  return p > 0 ? static_cast<double>(p) / (1.0 + params_.rate_error) : 0.0;
}

std::optional<std::int64_t> RegisterModel::next_sample_ns() const noexcept {
  if (configured_period_ns_ <= 0) return std::nullopt;
  return static_cast<std::int64_t>(std::ceil(next_sample_ns_));
}

void RegisterModel::fail_transfers(std::size_t n, std::errc e) {
  fail_count_ = n;
  fail_errc_ = e;
}

void RegisterModel::fail_always(std::optional<std::errc> e) {
  fail_always_ = e;
}

void RegisterModel::set_who_am_i(std::optional<std::uint8_t> value) {
  who_am_i_override_ = value;
  regs_[who_am_i_register()] = value ? *value : reset_values()[who_am_i_register()];
}

void RegisterModel::begin_reset(std::int64_t duration_ns) {
  produce_until(clock_.now_ns());
  regs_ = reset_values();
  if (who_am_i_override_) regs_[who_am_i_register()] = *who_am_i_override_;
  flush_fifo();
  reset_until_ns_ = clock_.now_ns() + static_cast<std::int64_t>(static_cast<double>(duration_ns) *
                                                                params_.reset_time_scale);
  configured_period_ns_ = 0;
  ++resets_;
}

void RegisterModel::spontaneous_reset() {
  begin_reset(0);
}

void RegisterModel::flush_fifo() {
  fifo_.clear();
  fifo_frame_index_.clear();
  fifo_frame_bytes_.clear();
  front_consumed_ = 0;
}

void RegisterModel::overflow_fifo() {
  produce_until(clock_.now_ns());
  const std::size_t cap = fifo_capacity();
  if (cap == 0) return;
  drivers::Sample s = feed_(clock_.now_ns());
  s.t_ns = clock_.now_ns();
  // Frames that overflow are lost anyway; they are not recorded as produced.
  const std::size_t guard = cap + 64;
  for (std::size_t i = 0; i < guard && fifo_.size() < cap + 1; ++i) {
    frame_.clear();
    fifo_frame(s, frame_);
    if (frame_.empty()) return;
    if (fifo_.size() + frame_.size() > cap) {
      on_fifo_overflow();
      if (fifo_stop_on_full()) return;
      while (!fifo_.empty() && fifo_.size() + frame_.size() > cap)
        pop_fifo_byte();
    }
    fifo_.insert(fifo_.end(), frame_.begin(), frame_.end());
    fifo_frame_index_.push_back(std::numeric_limits<std::size_t>::max());
    fifo_frame_bytes_.push_back(frame_.size());
  }
}

std::uint8_t RegisterModel::pop_fifo_byte() {
  if (fifo_.empty()) return 0;
  const std::uint8_t b = fifo_.front();
  fifo_.pop_front();
  if (++front_consumed_ >= fifo_frame_bytes_.front()) {
    if (fifo_frame_index_.front() != std::numeric_limits<std::size_t>::max()) {
      if (params_.keep_history) read_log_.push_back(fifo_frame_index_.front());
    }
    fifo_frame_index_.pop_front();
    fifo_frame_bytes_.pop_front();
    front_consumed_ = 0;
  }
  return b;
}

void RegisterModel::push_fifo_frame(const drivers::Sample& s) {
  frame_.clear();
  fifo_frame(s, frame_);
  if (frame_.empty()) return;
  const std::size_t cap = fifo_capacity();
  if (fifo_.size() + frame_.size() > cap) {
    on_fifo_overflow();
    if (fifo_stop_on_full()) return;
    // Overwrite the oldest whole frames (a simplification: the MPU-6050 overwrites bytes).
    while (!fifo_.empty() && fifo_.size() + frame_.size() > cap) {
      const std::size_t n = fifo_frame_bytes_.front() - front_consumed_;
      for (std::size_t i = 0; i < n; ++i)
        fifo_.pop_front();
      fifo_frame_index_.pop_front();
      fifo_frame_bytes_.pop_front();
      front_consumed_ = 0;
    }
  }
  fifo_.insert(fifo_.end(), frame_.begin(), frame_.end());
  fifo_frame_index_.push_back(produced_count_ - 1);
  fifo_frame_bytes_.push_back(frame_.size());
}

void RegisterModel::produce_until(std::int64_t now_ns) {
  const std::int64_t period = nominal_period_ns();
  if (period <= 0 || now_ns < reset_until_ns_) {
    configured_period_ns_ = 0;
    return;
  }
  const double true_period = static_cast<double>(period) / (1.0 + params_.rate_error);
  if (period != configured_period_ns_) {
    // Newly started or a new rate: the first sample comes one period after the change.
    configured_period_ns_ = period;
    next_sample_ns_ = static_cast<double>(now_ns) + true_period;
    return;
  }
  while (next_sample_ns_ <= static_cast<double>(now_ns)) {
    const auto t = static_cast<std::int64_t>(std::llround(next_sample_ns_));
    drivers::Sample s = feed_(t);
    s.t_ns = t;
    if (params_.keep_history) produced_.push_back(s);
    ++produced_count_;
    latch_data_registers(s);
    push_fifo_frame(s);
    if (drdy_ && !drdy_stuck_ && data_ready_enabled())
      drdy_->push_edge(t + params_.drdy_latency_ns);
    next_sample_ns_ += true_period;
  }
}

void RegisterModel::tick() {
  produce_until(clock_.now_ns());
}

drivers::Result<void> RegisterModel::check_fault() {
  ++transfers_;
  if (!reachable()) return drivers::error(std::errc::no_such_device_or_address);
  if (fail_always_) return drivers::error(*fail_always_);
  if (fail_count_ > 0) {
    --fail_count_;
    return drivers::error(fail_errc_);
  }
  if (params_.nak_during_reset && clock_.now_ns() < reset_until_ns_) {
    return drivers::error(std::errc::no_such_device_or_address);
  }
  return {};
}

drivers::Result<void> RegisterModel::read(std::uint8_t reg, std::span<std::uint8_t> out) {
  produce_until(clock_.now_ns());
  if (auto r = check_fault(); !r) return r;
  const auto fifo_reg = fifo_data_register();
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (fifo_reg && reg == *fifo_reg) {
      out[i] = pop_fifo_byte();
      continue;
    }
    const auto r = static_cast<std::uint8_t>(reg + i);
    const auto v = on_read(r);
    out[i] = v ? *v : regs_[r];
  }
  return {};
}

drivers::Result<void> RegisterModel::write(std::uint8_t reg, std::span<const std::uint8_t> data) {
  produce_until(clock_.now_ns());
  if (auto r = check_fault(); !r) return r;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const auto r = static_cast<std::uint8_t>(reg + i);
    if (r == who_am_i_register()) continue;  // read-only
    regs_[r] = data[i];
    on_write(r, data[i]);
  }
  produce_until(clock_.now_ns());  // a new rate takes effect from now
  return {};
}

}  // namespace quatd::sim
