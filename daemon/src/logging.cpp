// SPDX-License-Identifier: MIT
#include "quatd/daemon/logging.hpp"

#include <cstdlib>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/sinks/systemd_sink.h>

namespace quatd::daemon {

std::shared_ptr<spdlog::sinks::sink> make_log_sink(const std::string& target) {
  const bool journal = target == "journal" || (target == "auto" && std::getenv("JOURNAL_STREAM"));
  if (journal) return std::make_shared<spdlog::sinks::systemd_sink_st>();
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
