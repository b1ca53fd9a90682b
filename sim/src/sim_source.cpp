// SPDX-License-Identifier: MIT
// The generator is wrapped as a SampleStream, so pacing, looping and time bases are exactly
// those of a replay.
#include "quatd/sim/sim_source.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "quatd/sim/sim_options.hpp"

namespace quatd::sim {
namespace {

class GeneratorStream final : public SampleStream {
 public:
  explicit GeneratorStream(const SimConfig& config) : generator_(config) {}
  std::optional<drivers::Sample> next() override {
    auto s = generator_.next();
    if (!s) return std::nullopt;
    return s->sample;
  }
  void rewind() override { generator_.restart(); }
  [[nodiscard]] std::optional<std::int64_t> period_ns() const override {
    return std::llround(1e9 / generator_.config().rate_hz);
  }
  [[nodiscard]] std::string describe() const override {
    const SimConfig& c = generator_.config();
    return fmt::format("motion {}, {} Hz, seed {}, noise {}{}, {}", to_string(c.motion), c.rate_hz,
                       c.seed, c.noise_name, c.with_mag ? "" : ", no mag",
                       c.duration_s ? fmt::format("{} s", *c.duration_s) : "endless");
  }
  void append_counters(std::vector<drivers::Counter>& out) const override {
    out.push_back({"dropped", generator_.dropped()});
  }

 private:
  Generator generator_;
};

}  // namespace

SimSource::SimSource(const SimConfig& config, const PacingOptions& options,
                     const drivers::Clock& clock)
    : PacedSource(std::make_unique<GeneratorStream>(config), options, clock) {}

std::string SimSource::describe() const {
  return "sim:" + PacedSource::describe();
}

std::unique_ptr<SimSource> make_sim_source(const drivers::SourceUri& uri,
                                           const drivers::Clock& clock) {
  if (uri.scheme != "sim") {
    throw drivers::UriError(fmt::format("source URI '{}': not a sim: URI", uri.original));
  }
  if (!uri.path.empty()) {
    throw drivers::UriError(fmt::format(
        "source URI '{}': sim takes no path, only options (sim:?motion=sine)", uri.original));
  }
  const PacingOptions pacing = pacing_options_from_uri(uri);
  std::vector<std::pair<std::string, std::string>> options;
  for (const auto& [k, v] : uri.options)
    if (k != "speed" && k != "loop" && k != "time") options.emplace_back(k, v);
  SimConfig config;
  try {
    apply_sim_options(config, options);
    return std::make_unique<SimSource>(config, pacing, clock);
  } catch (const std::invalid_argument& e) {
    throw drivers::UriError(fmt::format("source URI '{}': {}", uri.original, e.what()));
  }
}

}  // namespace quatd::sim
