// SPDX-License-Identifier: MIT
// The daemon's loggers: to the journal when running under systemd (JOURNAL_STREAM is set) or
// when asked, else to stderr.
#pragma once

#include <memory>
#include <string>

#include <spdlog/logger.h>

namespace quatd::daemon {

/// The journal's SYSLOG_IDENTIFIER of every line the daemon logs there (journalctl -t quatd).
inline constexpr const char* kJournalIdentifier = "quatd";

/// `target` "auto", "stderr" or "journal"; `level` as in daemon.log_level.
std::shared_ptr<spdlog::sinks::sink> make_log_sink(const std::string& target);
std::shared_ptr<spdlog::logger> make_logger(const std::string& name,
                                            std::shared_ptr<spdlog::sinks::sink> sink,
                                            const std::string& level);

}  // namespace quatd::daemon
