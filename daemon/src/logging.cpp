// SPDX-License-Identifier: MIT
// The stderr sink never blocks the loop: a pipe that nobody reads (or a slow terminal) would
// otherwise stop every client when its buffer fills. Lines that cannot be written at once are
// dropped and counted, and the next line that gets through is preceded by that count.
#include "quatd/daemon/logging.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <fmt/format.h>
#include <spdlog/details/null_mutex.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/systemd_sink.h>

namespace quatd::daemon {
namespace {

class NonBlockingStderrSink final : public spdlog::sinks::base_sink<spdlog::details::null_mutex> {
 public:
  NonBlockingStderrSink() {
    struct stat st {};
    if (::fstat(STDERR_FILENO, &st) != 0) return;
    if (S_ISSOCK(st.st_mode)) {
      socket_ = true;
    } else if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) {
      // O_NONBLOCK on fd 2 itself would change the file description that the parent (a shell,
      // a supervisor) shares; a description of our own for the same pipe or terminal does not.
      own_ = ::open("/proc/self/fd/2", O_WRONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
      if (own_ < 0) probe_ = true;
    }
    // A regular file does not block on a full buffer: plain writes to fd 2.
  }
  ~NonBlockingStderrSink() override {
    if (own_ >= 0) ::close(own_);
  }
  NonBlockingStderrSink(const NonBlockingStderrSink&) = delete;
  NonBlockingStderrSink& operator=(const NonBlockingStderrSink&) = delete;

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
    if (dropped_ > 0) {
      const std::string note =
          fmt::format("{}[{} log lines dropped: stderr was full]\n", cut_ ? "\n" : "", dropped_);
      if (!write_line(note)) {
        ++dropped_;
        return;
      }
      dropped_ = 0;
      cut_ = false;
    }
    if (!write_line({line.data(), line.size()})) ++dropped_;
  }
  void flush_() override {}

 private:
  /// One attempt per line; false when the line (or its end) could not be written now.
  bool write_line(std::string_view s) {
    const int fd = own_ >= 0 ? own_ : STDERR_FILENO;
    std::size_t done = 0;
    while (done < s.size()) {
      if (probe_) {
        pollfd p{fd, POLLOUT, 0};
        if (::poll(&p, 1, 0) != 1 || !(p.revents & POLLOUT)) break;
      }
      const ssize_t n =
          socket_ ? ::send(fd, s.data() + done, s.size() - done, MSG_DONTWAIT | MSG_NOSIGNAL)
                  : ::write(fd, s.data() + done, s.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    // Part of a line went out (only a line longer than PIPE_BUF can be cut on a pipe): the
    // note that follows starts on a line of its own.
    if (done > 0 && done < s.size()) cut_ = true;
    return done == s.size();
  }

  int own_ = -1;
  bool socket_ = false;
  bool probe_ = false;  ///< no description of our own: poll() before each write
  bool cut_ = false;
  std::uint64_t dropped_ = 0;
};

}  // namespace

std::shared_ptr<spdlog::sinks::sink> make_log_sink(const std::string& target) {
  const bool journal = target == "journal" || (target == "auto" && std::getenv("JOURNAL_STREAM"));
  if (journal) {
    // One SYSLOG_IDENTIFIER for the whole daemon, so that `journalctl -t quatd` finds every
    // line (by default the sink uses each logger's name, e.g. "daemon.publisher"); the logger
    // name stays at the start of the message.
    auto sink = std::make_shared<spdlog::sinks::systemd_sink_st>(kJournalIdentifier, true);
    sink->set_pattern("%n: %v");
    return sink;
  }
  return std::make_shared<NonBlockingStderrSink>();
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& name,
                                            std::shared_ptr<spdlog::sinks::sink> sink,
                                            const std::string& level) {
  auto log = std::make_shared<spdlog::logger>(name, std::move(sink));
  log->set_level(spdlog::level::from_str(level));
  return log;
}

}  // namespace quatd::daemon
