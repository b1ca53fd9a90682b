// SPDX-License-Identifier: MIT
// Pacing works on integer nanoseconds throughout: a delivered time is the stream's time plus
// integer shifts (loop passes, host offset), never rescaled, so differences between samples are
// exactly the stream's and fusing a replay equals fusing its log. Only the *due* times are
// divided by the speed. One sample is read ahead so that the due time of the next one is known
// and a malformed row is found before the caller waits for it.
#include "quatd/sim/paced_source.hpp"

#include <cmath>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "quatd/recording/format_error.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::sim {
namespace {

// The loop spacing for a one-sample stream without a nominal rate: any positive value keeps
// times increasing; 10 ms is a typical IMU period.
constexpr std::int64_t kFallbackPeriodNs = 10'000'000;
// While the stream waits for data, the caller wakes on poll_fd(); this deadline is only a
// backstop for a descriptor that never signals (it costs one read every second).
constexpr std::int64_t kWaitRecheckNs = 1'000'000'000;

}  // namespace

PacingOptions pacing_options_from_uri(const drivers::SourceUri& uri) {
  PacingOptions o;
  o.speed = uri.number("speed", 1.0, 0.0, 1e6);
  o.loop = uri.flag("loop", false);
  const std::string time = uri.text("time", "host");
  if (time == "host") {
    o.time = TimeBase::kHost;
  } else if (time == "log") {
    o.time = TimeBase::kLog;
  } else {
    throw drivers::UriError(fmt::format("source URI '{}': option time='{}' must be 'host' or 'log'",
                                        uri.original, time));
  }
  return o;
}

PacedSource::PacedSource(std::unique_ptr<SampleStream> stream, const PacingOptions& options,
                         const drivers::Clock& clock)
    : stream_(std::move(stream)), options_(options), start_ns_(clock.now_ns()) {
  if (!stream_) throw std::invalid_argument("PacedSource: no stream");
  if (!(options_.speed >= 0.0) || !std::isfinite(options_.speed)) {
    throw std::invalid_argument(fmt::format("PacedSource: bad speed {}", options_.speed));
  }
  if (options_.max_batch == 0) options_.max_batch = 1;
  fetch();
}

std::string PacedSource::describe() const {
  return fmt::format("{} (speed {}, loop {}, time {})", stream_->describe(),
                     options_.speed == 0.0 ? std::string("max") : fmt::format("{}", options_.speed),
                     options_.loop ? "on" : "off",
                     options_.time == TimeBase::kHost ? "host" : "log");
}

std::optional<std::int64_t> PacedSource::time_offset_ns() const noexcept {
  if (!first_t_ns_) return std::nullopt;
  return options_.time == TimeBase::kHost ? start_ns_ - *first_t_ns_ : 0;
}

std::int64_t PacedSource::due_ns(std::int64_t stream_t_ns) const noexcept {
  const std::int64_t since_first = stream_t_ns - *first_t_ns_;
  if (options_.speed == 1.0) return start_ns_ + since_first;
  return start_ns_ + std::llround(static_cast<double>(since_first) / options_.speed);
}

void PacedSource::fail(std::uint64_t& counter, const std::string& message) {
  ++counter;
  last_error_ = message;
  pending_.reset();
}

void PacedSource::fetch() {
  pending_.reset();
  waiting_ = false;
  try {
    std::optional<drivers::Sample> s = stream_->next();
    bool new_pass = false;
    if (!s && options_.loop && pass_samples_ > 0) {
      const std::int64_t period = stream_->period_ns().value_or(
          pass_samples_ > 1
              ? (pass_last_ns_ - pass_first_ns_) / static_cast<std::int64_t>(pass_samples_ - 1)
              : kFallbackPeriodNs);
      loop_shift_ns_ += pass_last_ns_ - pass_first_ns_ + std::max<std::int64_t>(period, 1);
      stream_->rewind();
      ++loops_;
      pass_samples_ = 0;
      s = stream_->next();
      new_pass = true;
    }
    if (!s) return;
    if (new_pass) s->flags |= drivers::kSampleNewSegment;
    if (pass_samples_++ == 0) pass_first_ns_ = s->t_ns;
    pass_last_ns_ = s->t_ns;
    const std::int64_t t = s->t_ns + loop_shift_ns_;
    if (!first_t_ns_) first_t_ns_ = t;
    pending_due_ns_ = due_ns(t);
    s->t_ns = options_.time == TimeBase::kHost ? t + (start_ns_ - *first_t_ns_) : t;
    pending_ = s;
  } catch (const recording::WouldBlock&) {
    waiting_ = true;  // fetched again when the stream's descriptor is readable
  } catch (const recording::FormatError& e) {
    fail(bad_rows_, e.what());
  } catch (const std::exception& e) {
    fail(read_errors_, e.what());
  }
}

std::optional<std::int64_t> PacedSource::step(std::int64_t now_ns,
                                              std::vector<drivers::Sample>& out) {
  if (state_ == drivers::SourceState::kEnded) return std::nullopt;
  if (waiting_) {
    // Pacing starts with the first sample, however long it took to come.
    if (!first_t_ns_) start_ns_ = now_ns;
    fetch();
  }
  std::size_t appended = 0;
  const bool max_speed = options_.speed == 0.0;
  while (pending_ && (max_speed ? appended < options_.max_batch : pending_due_ns_ <= now_ns)) {
    out.push_back(*pending_);
    ++appended;
    ++samples_;
    fetch();
  }
  if (!pending_ && waiting_) {
    if (appended > 0) state_ = drivers::SourceState::kStreaming;
    return now_ns + kWaitRecheckNs;
  }
  if (!pending_) {
    if (appended == 0) {
      state_ = drivers::SourceState::kEnded;
      return std::nullopt;
    }
    state_ = drivers::SourceState::kStreaming;
    return now_ns;  // the end is reported by the next call
  }
  state_ = drivers::SourceState::kStreaming;
  return max_speed ? now_ns : pending_due_ns_;
}

int PacedSource::poll_fd() const noexcept {
  return waiting_ ? stream_->poll_fd() : -1;
}

std::vector<drivers::Counter> PacedSource::counters() const {
  std::vector<drivers::Counter> c{{"samples", samples_},
                                  {"loops", loops_},
                                  {"bad_rows", bad_rows_},
                                  {"read_errors", read_errors_}};
  stream_->append_counters(c);
  return c;
}

}  // namespace quatd::sim
