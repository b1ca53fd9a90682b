// SPDX-License-Identifier: MIT
// PacedSource: a SampleStream released on the host clock at a chosen speed — the pacing that
// the replay: and sim: sources share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/source.hpp"
#include "quatd/drivers/source_uri.hpp"
#include "quatd/sim/sample_stream.hpp"

namespace quatd::sim {

/// Which time line the delivered samples carry.
enum class TimeBase {
  kHost,  ///< the stream's times plus one constant integer-ns offset that puts the first sample
          ///< at the host time the source started (differences stay exactly the stream's)
  kLog,   ///< the stream's own times, unchanged
};

struct PacingOptions {
  /// 1 = real time, 2 = twice as fast, 0 = as fast as possible (bounded batches). ≥ 0.
  double speed = 1.0;
  /// Start again at the end; the times keep increasing by the stream's span plus one sample
  /// period per pass (the period is the stream's nominal one, else its mean interval).
  bool loop = false;
  TimeBase time = TimeBase::kHost;
  /// Samples appended per step() at speed 0, so that the caller's loop stays responsive.
  std::size_t max_batch = 1024;
};

/// The options `speed`, `loop` and `time` of a source URI (defaults as in PacingOptions);
/// throws drivers::UriError naming the key for a bad value. Does not check unknown keys.
PacingOptions pacing_options_from_uri(const drivers::SourceUri& uri);

/// Releases stream samples by the clock: sample k is due at start + (t_k − t_0) / speed, where
/// start is the clock's time when the source is constructed (so construct it when the caller's
/// loop is about to run: samples due before the first step() all come at that step). step() appends
/// every sample due by `now_ns` and returns when the next one is due; at speed 0 it appends up
/// to max_batch samples and returns `now_ns` (call again at once). A call that appends samples
/// never returns nullopt: the end (nullopt, state kEnded) is reported by the next call, so a
/// caller never has to look at `out` after nullopt. Never sleeps.
///
/// A stream that has no data yet (recording::WouldBlock, a log on a FIFO) is waited for on
/// poll_fd(): the source stays `starting` (or `streaming`) and pacing starts with the first
/// sample that comes.
///
/// A malformed stream (FormatError) or an I/O error ends the source: it is counted
/// (`bad_rows` / `read_errors`), described by last_error(), and nothing after it is delivered.
///
/// Counters: `samples` (delivered), `loops` (restarts), `bad_rows`, `read_errors`, then the
/// stream's own.
class PacedSource : public drivers::Source {
 public:
  /// `clock` is the time line of the `now_ns` passed to step() (the daemon's monotonic clock,
  /// or a ManualClock in tests); its time now is the start. It is only read here.
  PacedSource(std::unique_ptr<SampleStream> stream, const PacingOptions& options,
              const drivers::Clock& clock);

  [[nodiscard]] std::string describe() const override;
  std::optional<std::int64_t> step(std::int64_t now_ns, std::vector<drivers::Sample>& out) override;
  /// The stream's descriptor while it waits for data (a log on a FIFO), else -1.
  [[nodiscard]] int poll_fd() const noexcept override;
  [[nodiscard]] drivers::SourceState state() const noexcept override { return state_; }
  [[nodiscard]] std::vector<drivers::Counter> counters() const override;
  [[nodiscard]] bool host_time() const noexcept override {
    return options_.time == TimeBase::kHost;
  }

  /// Why the source ended early ("log.csv:12: column 3 (gy): not a number: 'abc'"), or empty.
  [[nodiscard]] const std::string& last_error() const noexcept { return last_error_; }
  [[nodiscard]] std::string failure() const override { return last_error_; }
  [[nodiscard]] const PacingOptions& options() const noexcept { return options_; }
  /// The host time (ns) the source started at.
  [[nodiscard]] std::int64_t start_ns() const noexcept { return start_ns_; }
  /// The host-minus-stream offset (ns) added with TimeBase::kHost; known once the first sample
  /// has been read (at construction, unless the stream is empty or malformed at once).
  [[nodiscard]] std::optional<std::int64_t> time_offset_ns() const noexcept;

 protected:
  [[nodiscard]] const SampleStream& stream() const noexcept { return *stream_; }

 private:
  void fetch();
  void fail(std::uint64_t& counter, const std::string& message);
  [[nodiscard]] std::int64_t due_ns(std::int64_t stream_t_ns) const noexcept;

  std::unique_ptr<SampleStream> stream_;
  PacingOptions options_;
  drivers::SourceState state_ = drivers::SourceState::kStarting;
  std::int64_t start_ns_;
  std::optional<std::int64_t> first_t_ns_;  // stream time of the very first sample
  std::int64_t loop_shift_ns_ = 0;          // added to the stream's times of the current pass
  std::int64_t pass_first_ns_ = 0;
  std::int64_t pass_last_ns_ = 0;
  std::uint64_t pass_samples_ = 0;
  bool waiting_ = false;  // the stream had no data yet (WouldBlock): no pending_, not ended
  std::optional<drivers::Sample> pending_;  // the next sample, its t_ns already shifted by loop
  std::int64_t pending_due_ns_ = 0;
  std::uint64_t samples_ = 0;
  std::uint64_t loops_ = 0;
  std::uint64_t bad_rows_ = 0;
  std::uint64_t read_errors_ = 0;
  std::string last_error_;
};

}  // namespace quatd::sim
