// SPDX-License-Identifier: MIT
#include "quatd/daemon/logging.hpp"

#include <cstdlib>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/sinks/systemd_sink.h>

namespace quatd::daemon {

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
  return std::make_shared<spdlog::sinks::stderr_sink_st>();
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& name,
                                            std::shared_ptr<spdlog::sinks::sink> sink,
                                            const std::string& level) {
  auto log = std::make_shared<spdlog::logger>(name, std::move(sink));
  log->set_level(spdlog::level::from_str(level));
  return log;
}

}  // namespace quatd::daemon
