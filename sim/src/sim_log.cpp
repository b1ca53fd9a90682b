// SPDX-License-Identifier: MIT
#include "quatd/sim/sim_log.hpp"

#include <stdexcept>

#include "quatd/recording/writer.hpp"

namespace quatd::sim {

std::uint64_t write_sim_log(Generator& generator, const std::string& path,
                            const std::string& source) {
  if (!generator.slots()) throw std::invalid_argument("an endless simulation cannot be a log");
  const bool mag = generator.config().with_mag;
  recording::Header header;
  header.comments.push_back("source=" + source);
  for (auto& line : generator.metadata())
    header.comments.push_back(std::move(line));
  header.columns = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
  if (mag) header.columns.insert(header.columns.end(), {"mx", "my", "mz"});
  header.columns.insert(header.columns.end(), {"qw", "qx", "qy", "qz"});
  // Only a profile that moves along its x axis has a speed (docs/log-format.md).
  const bool speed = generator.config().motion == Motion::kVehicle;
  if (speed) header.columns.emplace_back("speed");
  recording::Writer writer(path, header);
  std::uint64_t rows = 0;
  const auto vec = [&writer](const fusion::Vec3& v) {
    writer.cell(v.x);
    writer.cell(v.y);
    writer.cell(v.z);
  };
  while (const auto s = generator.next()) {
    // A division (correctly rounded) rather than ·1e-9 keeps the written times short
    // ("0.029991397"); seconds_to_ns gives back the same ns for any run shorter than months.
    writer.cell(static_cast<double>(s->sample.t_ns) / 1e9);
    vec(s->sample.gyro);
    vec(s->sample.accel);
    if (mag && s->sample.mag) {
      vec(*s->sample.mag);
    } else if (mag) {
      for (int i = 0; i < 3; ++i)
        writer.empty_cell();
    }
    writer.cell(s->truth.w);
    vec(s->truth.vec());
    if (speed) writer.cell(s->speed_m_s.value_or(0.0));
    writer.end_row();
    ++rows;
  }
  writer.close();
  return rows;
}

}  // namespace quatd::sim
