// SPDX-License-Identifier: MIT
// quatctl simulate [--motion M] [--duration S] [--rate HZ] [--seed N] [--noise none|default]
// [--no-mag] [--set KEY=VALUE]... -o OUT.csv: a synthetic log with truth columns
// (docs/simulation.md). Options are turned into the same key=value list a sim: URI carries,
// so both accept exactly the same values.
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "quatd/sim/generator.hpp"
#include "quatd/sim/sim_log.hpp"
#include "quatd/sim/sim_options.hpp"

namespace quatd::quatctl {
namespace {

struct SimulateOptions {
  std::string output;
  std::string motion = "sine";
  std::string duration = "60";
  std::string rate = "100";
  std::string seed = "1";
  std::string noise = "default";
  bool no_mag = false;
  bool quiet = false;
  std::vector<std::string> set;
};

void run_simulate(const SimulateOptions& o) {
  std::vector<std::pair<std::string, std::string>> options = {
      {"motion", o.motion}, {"duration", o.duration}, {"rate", o.rate},
      {"seed", o.seed},     {"noise", o.noise},       {"mag", o.no_mag ? "0" : "1"}};
  for (const auto& kv : o.set) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw UsageError(fmt::format("--set '{}': expected KEY=VALUE", kv));
    options.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
  }
  std::string source = "quatctl simulate";
  for (const auto& [k, v] : options)
    source += fmt::format(" {}={}", k, v);
  sim::SimConfig config;
  std::unique_ptr<sim::Generator> generator;
  try {
    sim::apply_sim_options(config, options);
    generator = std::make_unique<sim::Generator>(config);
  } catch (const std::invalid_argument& e) {
    // Name the command-line option where there is one.
    std::string what = e.what();
    for (const char* key : {"motion", "duration", "rate", "seed", "noise"}) {
      if (what.rfind(fmt::format("option {}=", key), 0) == 0) {
        what = "--" + what.substr(7);
        break;
      }
    }
    throw UsageError(what);
  }
  const std::uint64_t rows = sim::write_sim_log(*generator, o.output, source);
  if (!o.quiet) {
    fmt::print(stderr, "simulated {} samples ({} s of motion {} at {} Hz, seed {}{}) -> {}\n", rows,
               o.duration, o.motion, o.rate, o.seed,
               generator->dropped() ? fmt::format(", {} dropped", generator->dropped()) : "",
               o.output);
  }
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand("simulate", "write a synthetic log with exact truth columns");
  cmd->add_option("-o,--output", opts->output,
                  "output log (CSV, docs/log-format.md; '-' for stdout)")
      ->required();
  cmd->add_option("--motion", opts->motion,
                  "static, rotation, sine, coning, random or vehicle (default sine)");
  cmd->add_option("--duration", opts->duration, "length in seconds (default 60)");
  cmd->add_option("--rate", opts->rate, "sample rate in Hz (default 100)");
  cmd->add_option("--seed", opts->seed, "seed of every random number (default 1)");
  cmd->add_option("--noise", opts->noise,
                  "none (perfect sensors) or default (consumer MEMS IMU; the default)");
  cmd->add_flag("--no-mag", opts->no_mag, "no magnetometer columns (6D)");
  cmd->add_option("--set", opts->set,
                  "KEY=VALUE: a profile, field or sensor parameter (docs/simulation.md), "
                  "repeatable");
  cmd->add_flag("-q,--quiet", opts->quiet, "print no summary");
  cmd->callback([opts] { run_simulate(*opts); });
}

}  // namespace quatd::quatctl
