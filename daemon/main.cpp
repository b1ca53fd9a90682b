// SPDX-License-Identifier: MIT
// quatd: the composition root. Reads the command line and the configuration, fills the table
// of source kinds, builds the daemon and runs it. Exit status: 0 success, 2 bad usage or bad
// configuration, 1 runtime failure (docs/configuration.md).
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <exception>
#include <system_error>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "quatd/client/guarded_main.hpp"
#include "quatd/daemon/command_line.hpp"
#include "quatd/daemon/daemon.hpp"
#include "quatd/daemon/listeners.hpp"
#include "quatd/daemon/logging.hpp"
#include "quatd/daemon/notifier.hpp"
#include "quatd/daemon/source_factory.hpp"
#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/i2c/i2c_source.hpp"
#include "quatd/drivers/iio/iio_source.hpp"
#include "quatd/drivers/linux/gpiod_data_ready_line.hpp"
#include "quatd/drivers/serial/serial_source.hpp"
#include "quatd/drivers/spi/make_spi_source.hpp"
#include "quatd/recording/format_error.hpp"
#include "quatd/sim/i2c/chip_sim_source.hpp"
#include "quatd/sim/replay_source.hpp"

namespace {

quatd::daemon::SourceFactory make_source_factory(const std::shared_ptr<spdlog::sinks::sink>& sink,
                                                 const std::string& level) {
  using namespace quatd;
  daemon::SourceFactory f;
  // One line per kind of source.
  f.add("replay", sim::make_replay_source);
  f.add("sim", [=](const drivers::SourceUri& u, const drivers::Clock& c) {
    return sim::make_sim_scheme_source(u, c, daemon::make_logger("sim.i2c", sink, level));
  });
  f.add("serial", [=](const drivers::SourceUri& u, const drivers::Clock& c) {
    return drivers::make_serial_source(u, c, daemon::make_logger("drivers.serial", sink, level));
  });
  f.add("i2c", [=](const drivers::SourceUri& u, const drivers::Clock& c) {
    return drivers::i2c::make_i2c_source(u, c, daemon::make_logger("drivers.i2c", sink, level));
  });
  f.add("spi", [=](const drivers::SourceUri& u, const drivers::Clock& c) {
    return drivers::spi::make_spi_source(u, c, daemon::make_logger("drivers.spi", sink, level));
  });
  f.add("iio", [=](const drivers::SourceUri& u, const drivers::Clock& c) {
    return drivers::iio::make_iio_source(u, c, daemon::make_logger("drivers.iio", sink, level));
  });
  return f;
}

// A failure that stops the daemon after logging started: logged, and also on stderr unless
// the log already goes there (a terminal user would otherwise see it twice).
int report_fatal(spdlog::logger& log, const quatd::daemon::Config& config, const std::exception& e,
                 int status) {
  log.critical("{}", e.what());
  if (config.log_target == "auto" && !std::getenv("JOURNAL_STREAM")) return status;
  fmt::print(stderr, "quatd: {}\n", e.what());
  return status;
}

int run_daemon(int argc, char** argv) {
  using namespace quatd;
  CLI::App app{"quatd: IMU samples in, orientation out (socket protocol v1)"};
  app.set_version_flag("--version", QUATD_VERSION);
  daemon::CommandLine cli;
  cli.add_to(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  // Signals are taken through the daemon's signalfd; blocked before any thread could exist.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  sigprocmask(SIG_BLOCK, &set, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  // Source deadlines are timerfds; the default 50 µs timer slack would add that much latency
  // to every paced sample.
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);

  daemon::Config config;
  try {
    config = cli.build();
  } catch (const daemon::ConfigError& e) {
    fmt::print(stderr, "quatd: {}\n", e.what());
    return 2;
  }
  if (::geteuid() == 0 && !config.allow_root) {
    fmt::print(stderr,
               "quatd: daemon.allow_root: refusing to run as root (use a dedicated user, or set "
               "daemon.allow_root = true / --allow-root)\n");
    return 2;
  }
  auto sink = daemon::make_log_sink(config.log_target);
  auto log = daemon::make_logger("daemon", sink, config.log_level);
  auto publisher_log = daemon::make_logger("daemon.publisher", sink, config.log_level);

  const drivers::MonotonicClock clock;
  const daemon::SourceFactory factory = make_source_factory(sink, config.log_level);
  daemon::DaemonParts parts;
  const bool several = config.sources.size() > 1;
  for (const auto& spec : config.sources) {
    // One source keeps the messages it always had; with several, each names its source.
    const std::string key =
        several ? fmt::format("source.uri ({})", spec.name) : std::string("source.uri");
    try {
      const auto uri = drivers::SourceUri::parse(spec.uri);
      parts.sources.push_back({spec.name, factory.make(uri, clock),
                               [&factory, uri, &clock] { return factory.make(uri, clock); }});
    } catch (const drivers::UriError& e) {
      fmt::print(stderr, "quatd: {}: {}\n", key, e.what());
      return 2;
    } catch (const recording::FormatError& e) {
      fmt::print(stderr, "quatd: {}: {}\n", key, e.what());
      return 2;
    } catch (const std::exception& e) {
      fmt::print(stderr, "quatd: opening the source{}: {}\n",
                 several ? fmt::format(" {}", spec.name) : std::string(), e.what());
      return 1;
    }
  }

  for (const auto& t : config.triggers) {
    try {
      parts.triggers.push_back(
          {t.name, std::make_unique<drivers::linux_io::GpiodDataReadyLine>(t.chip, t.offset)});
    } catch (const std::exception& e) {
      fmt::print(stderr, "quatd: trigger.lines: {}: {}\n", t.name, e.what());
      return 1;
    }
  }

  daemon::SystemdNotifier notifier;
  parts.config = config;
  parts.clock = &clock;
  parts.notifier = &notifier;
  parts.sockets = daemon::activated_sockets();
  parts.log = log;
  parts.publisher_log = publisher_log;
  parts.release = QUATD_VERSION;
  // SIGHUP re-reads the configuration file and the calibration file.
  if (!cli.config_path.empty() || cli.calibration) parts.reload = [&cli] { return cli.build(); };
  try {
    daemon::Daemon d(std::move(parts));
    return d.run();
  } catch (const daemon::ConfigError& e) {
    return report_fatal(*log, config, e, 2);
  } catch (const std::exception& e) {
    return report_fatal(*log, config, e, 1);
  }
}

}  // namespace

int main(int argc, char** argv) {
  return quatd::client::guarded_main("quatd", [&] { return run_daemon(argc, argv); });
}
