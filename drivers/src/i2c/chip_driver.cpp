// SPDX-License-Identifier: MIT
// The shared chip state machine. Every step does a bounded amount of bus work and returns a
// deadline instead of sleeping (docs/contributing.md §4). Faults never throw: a failed transfer is
// counted and retried; kMaxConsecutiveErrors in a row, a configuration that does not verify, or a
// row that changed under us (spontaneous chip reset, brown-out) re-initialise the chip from Reset.
#include "quatd/drivers/i2c/chip_driver.hpp"

#include <algorithm>

#include <spdlog/spdlog.h>

namespace quatd::drivers::i2c {

std::string_view to_string(ChipState s) noexcept {
  switch (s) {
    case ChipState::kReset:
      return "reset";
    case ChipState::kWaitForReset:
      return "wait_for_reset";
    case ChipState::kConfigure:
      return "configure";
    case ChipState::kFifoRead:
      return "fifo_read";
  }
  return "unknown";
}

ChipDriver::ChipDriver(std::unique_ptr<RegisterBus> bus, std::shared_ptr<spdlog::logger> logger)
    : bus_owner_(std::move(bus)), bus_(*bus_owner_), logger_(std::move(logger)) {
  if (!logger_) logger_ = spdlog::default_logger();
}

ChipDriver::~ChipDriver() = default;

void ChipDriver::extra_counters(std::vector<Counter>&) const {}

std::int64_t ChipDriver::read_interval_ns() const {
  return std::max<std::int64_t>(nominal_period_ns(), 1'000'000);
}

Result<bool> ChipDriver::check_identity(std::uint8_t reg, std::uint8_t expected) {
  auto v = bus_.read_u8(reg);
  if (!v) return tl::unexpected(v.error());
  if (*v == expected) return true;
  ++counters_.bad_register;
  logger_->warn(
      "{} on {}: identity register 0x{:02X} reads 0x{:02X} after reset, expected 0x{:02X}", part(),
      bus_.describe(), reg, *v, expected);
  return false;
}

void ChipDriver::emit(Sample s, std::vector<Sample>& out) {
  if (gap_) {
    s.flags |= kSampleAfterGap;
    gap_ = false;
  }
  out.push_back(s);
}

void ChipDriver::request_reset(std::string_view why) {
  logger_->warn("{} on {}: re-initialising ({})", part(), bus_.describe(), why);
  ++counters_.resets;
  state_ = ChipState::kReset;
  consecutive_errors_ = 0;
  wake_ns_ = 0;
  gap_ = true;
}

std::int64_t ChipDriver::step(std::int64_t now_ns, std::vector<Sample>& out) {
  switch (state_) {
    case ChipState::kReset:
      return step_reset(now_ns);
    case ChipState::kWaitForReset:
      return step_wait(now_ns);
    case ChipState::kConfigure:
      return step_configure(now_ns);
    case ChipState::kFifoRead:
      return step_fifo(now_ns, out);
  }
  return now_ns + kRetryDelayNs;
}

std::int64_t ChipDriver::fail(std::int64_t now_ns, std::string_view what, std::error_code ec) {
  ++counters_.bad_transfer;
  ++consecutive_errors_;
  if (consecutive_errors_ == 1) {
    logger_->warn("{} on {}: {} failed: {}", part(), bus_.describe(), what, ec.message());
  }
  if (consecutive_errors_ >= kMaxConsecutiveErrors && state_ != ChipState::kReset) {
    request_reset(fmt::format("{} bus errors in a row", consecutive_errors_));
  }
  return now_ns + kRetryDelayNs;
}

std::int64_t ChipDriver::step_reset(std::int64_t now_ns) {
  if (now_ns < wake_ns_) return wake_ns_;
  if (auto r = start_reset(); !r) {
    // Stay in kReset: the write is retried after a delay; no re-initialisation loop.
    ++counters_.bad_transfer;
    ++consecutive_errors_;
    if (consecutive_errors_ == 1) {
      logger_->warn("{} on {}: reset command failed: {}", part(), bus_.describe(),
                    r.error().message());
    }
    // Back off (10 ms doubling to about 1.3 s) while nobody answers: a chip that went away must
    // not keep the loop busy.
    wake_ns_ = now_ns + (kRetryDelayNs << std::min(consecutive_errors_ - 1, 7));
    return wake_ns_;
  }
  reset_started_ns_ = now_ns;
  state_ = ChipState::kWaitForReset;
  wake_ns_ = now_ns + reset_wait_ns();
  return wake_ns_;
}

std::int64_t ChipDriver::step_wait(std::int64_t now_ns) {
  if (now_ns < wake_ns_) return wake_ns_;
  auto done = reset_complete();
  if (done && *done) {
    state_ = ChipState::kConfigure;
    configure_attempts_ = 0;
    consecutive_errors_ = 0;
    return step_configure(now_ns);
  }
  if (!done) ++counters_.bad_transfer;  // NAKs while the chip boots are expected but counted
  if (now_ns - reset_started_ns_ > kResetTimeoutNs) {
    logger_->warn("{} on {}: did not come back from reset within {} ms; resetting again", part(),
                  bus_.describe(), kResetTimeoutNs / 1'000'000);
    state_ = ChipState::kReset;
    wake_ns_ = now_ns;
    return now_ns;
  }
  wake_ns_ = now_ns + kRetryDelayNs;
  return wake_ns_;
}

std::int64_t ChipDriver::step_configure(std::int64_t now_ns) {
  if (now_ns < wake_ns_) return wake_ns_;
  const auto table = configuration();
  if (auto r = apply_table(bus_, table); !r) return fail(now_ns, "configuration write", r.error());
  auto bad = verify_table(bus_, table);
  if (!bad) return fail(now_ns, "configuration read-back", bad.error());
  if (*bad > 0) {
    counters_.bad_register += *bad;
    logger_->warn("{} on {}: {} configuration register(s) did not verify", part(), bus_.describe(),
                  *bad);
    if (++configure_attempts_ >= kMaxConfigureAttempts) {
      request_reset("configuration does not verify");
      return now_ns + kRetryDelayNs;
    }
    wake_ns_ = now_ns + kRetryDelayNs;
    return wake_ns_;
  }
  auto first = start_streaming(now_ns);
  if (!first) return fail(now_ns, "start of streaming", first.error());
  state_ = ChipState::kFifoRead;
  consecutive_errors_ = 0;
  gap_ = true;
  settled_ns_ = now_ns + *first;
  settling_ = true;
  next_check_ns_ = now_ns + check_interval_ns;
  if (!started_once_) {
    logger_->info("{} on {}: configured, {:.1f} Hz nominal", part(), bus_.describe(),
                  1e9 / static_cast<double>(nominal_period_ns()));
  }
  started_once_ = true;
  wake_ns_ = now_ns + *first;
  return wake_ns_;
}

std::int64_t ChipDriver::step_fifo(std::int64_t now_ns, std::vector<Sample>& out) {
  if (settling_) {
    if (now_ns < settled_ns_) return settled_ns_;
    if (auto r = discard_fifo(); !r) return fail(now_ns, "FIFO reset", r.error());
    settling_ = false;
    return now_ns + read_interval_ns();
  }
  if (now_ns >= next_check_ns_) {
    // One row per check (PX4's pattern): a chip that reset itself or lost power shows its
    // defaults again, which a full-table check every cycle would find only at a higher bus cost.
    const auto table = configuration();
    if (!table.empty()) {
      const auto& row = table[check_row_ % table.size()];
      ++check_row_;
      auto ok = check_setting(bus_, row);
      if (!ok) return fail(now_ns, "register check", ok.error());
      if (!*ok) {
        ++counters_.bad_register;
        request_reset(fmt::format("register 0x{:02X} changed under the driver", row.reg));
        return now_ns;
      }
    }
    next_check_ns_ = now_ns + check_interval_ns;
  }
  if (auto r = read_fifo(now_ns, out); !r) return fail(now_ns, "FIFO read", r.error());
  if (state_ != ChipState::kFifoRead) return now_ns;  // read_fifo asked for a reset
  consecutive_errors_ = 0;
  return now_ns + read_interval_ns();
}

}  // namespace quatd::drivers::i2c
