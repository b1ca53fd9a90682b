// SPDX-License-Identifier: MIT
// The replay is a SampleStream over recording::Reader + ImuColumns (one row in memory at a
// time); rewinding reopens the file, which keeps memory constant however long the log is.
#include "quatd/sim/replay_source.hpp"

#include <charconv>
#include <cmath>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::sim {
namespace {

class LogStream final : public SampleStream {
 public:
  explicit LogStream(std::string path) : path_(std::move(path)) { open(); }

  std::optional<drivers::Sample> next() override {
    if (!columns_) take_header();
    const recording::Row* row = reader_->next();
    if (!row) return std::nullopt;
    const recording::ImuRecord r = columns_->record(*row);
    drivers::Sample s;
    s.t_ns = recording::seconds_to_ns(r.t_s);
    s.gyro = r.gyro;
    s.accel = r.accel;
    s.mag = r.mag;
    s.temp_c = r.temp_c;
    s.speed_m_s = r.speed_m_s;
    return s;
  }

  void rewind() override { open(); }
  [[nodiscard]] std::optional<std::int64_t> period_ns() const override { return period_ns_; }
  [[nodiscard]] std::string describe() const override { return path_; }
  [[nodiscard]] int poll_fd() const noexcept override { return reader_ ? reader_->fd() : -1; }

 private:
  // Nonblocking, so that a log on a FIFO (or a device) that has no data yet never holds the
  // daemon's loop, neither when opening (a FIFO without a writer) nor when reading; a regular
  // file reads as before, its header here at once.
  void open() {
    columns_.reset();
    recording::ReaderOptions options;
    options.nonblocking = path_ != "-";
    reader_.emplace(path_, options);
    if (reader_->has_header()) take_header();
  }

  // Throws WouldBlock while the header is still incomplete.
  void take_header() {
    reader_->read_header();
    columns_.emplace(reader_->header(), reader_->path());
    if (const auto rate = reader_->header().meta("rate_hz")) {
      double hz = 0.0;
      const auto [p, ec] = std::from_chars(rate->data(), rate->data() + rate->size(), hz);
      if (ec == std::errc() && p == rate->data() + rate->size() && std::isfinite(hz) && hz > 0.0)
        period_ns_ = recording::seconds_to_ns(1.0 / hz);
    }
  }

  std::string path_;
  std::optional<recording::Reader> reader_;
  std::optional<recording::ImuColumns> columns_;
  std::optional<std::int64_t> period_ns_;
};

}  // namespace

ReplaySource::ReplaySource(const std::string& path, const PacingOptions& options,
                           const drivers::Clock& clock)
    : PacedSource(std::make_unique<LogStream>(path), options, clock), path_(path) {}

std::string ReplaySource::describe() const {
  return "replay:" + PacedSource::describe();
}

std::unique_ptr<ReplaySource> make_replay_source(const drivers::SourceUri& uri,
                                                 const drivers::Clock& clock) {
  if (uri.scheme != "replay") {
    throw drivers::UriError(fmt::format("source URI '{}': not a replay: URI", uri.original));
  }
  uri.check_known({"speed", "loop", "time"});
  if (uri.path.empty()) {
    throw drivers::UriError(
        fmt::format("source URI '{}': replay needs a log path (replay:PATH)", uri.original));
  }
  return std::make_unique<ReplaySource>(uri.path, pacing_options_from_uri(uri), clock);
}

}  // namespace quatd::sim
