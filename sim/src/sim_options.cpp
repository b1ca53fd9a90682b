// SPDX-License-Identifier: MIT
// One table from option name to setter, so the URI, the CLI and the docs share one list.
#include "quatd/sim/sim_options.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace quatd::sim {
namespace {

[[noreturn]] void bad(std::string_view key, std::string_view value, std::string_view why) {
  throw std::invalid_argument(fmt::format("option {}='{}': {}", key, value, why));
}

double number(std::string_view key, std::string_view text, std::string_view whole) {
  double v = 0.0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || p != text.data() + text.size() || !std::isfinite(v))
    bad(key, whole, "not a number");
  return v;
}

std::vector<double> numbers(std::string_view key, std::string_view text, std::size_t n) {
  std::vector<double> out;
  std::string_view rest = text;
  while (true) {
    const auto comma = rest.find(',');
    out.push_back(number(key, rest.substr(0, comma), text));
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (out.size() != n) bad(key, text, fmt::format("expected {} comma-separated numbers", n));
  return out;
}

fusion::Vec3 vec3(std::string_view key, std::string_view text) {
  const auto v = numbers(key, text, 3);
  return {v[0], v[1], v[2]};
}

using Setter = std::function<void(SimConfig&, std::string_view key, std::string_view value)>;

template <typename T>
Setter scalar(T SimConfig::*group, double T::*field) {
  return [group, field](SimConfig& c, std::string_view k, std::string_view v) {
    c.*group.*field = number(k, v, v);
  };
}
Setter motion_scalar(double MotionParams::*field) {
  return scalar(&SimConfig::motion_params, field);
}
Setter motion_vec(fusion::Vec3 MotionParams::*field) {
  return [field](SimConfig& c, std::string_view k, std::string_view v) {
    c.motion_params.*field = vec3(k, v);
  };
}

// gyro_noise_density, accel_bias, mag_lsb, …: every field of every channel, by name.
void add_channel_keys(std::vector<std::pair<std::string_view, Setter>>& t) {
  using Channel = ChannelModel SensorModel::*;
  struct Named {
    Channel channel;
    std::string_view keys[8];
  };
  static const Named channels[] = {
      {&SensorModel::gyro,
       {"gyro_noise_density", "gyro_bias", "gyro_bias_walk", "gyro_scale_error",
        "gyro_misalignment_rad", "gyro_lsb", "gyro_range", "gyro_matrix"}},
      {&SensorModel::accel,
       {"accel_noise_density", "accel_bias", "accel_bias_walk", "accel_scale_error",
        "accel_misalignment_rad", "accel_lsb", "accel_range", "accel_matrix"}},
      {&SensorModel::mag,
       {"mag_noise_density", "mag_bias", "mag_bias_walk", "mag_scale_error", "mag_misalignment_rad",
        "mag_lsb", "mag_range", "mag_matrix"}},
  };
  for (const auto& [ch, keys] : channels) {
    const auto scalar_field = [ch = ch](double ChannelModel::*f, bool positive) -> Setter {
      return [ch, f, positive](SimConfig& c, std::string_view k, std::string_view v) {
        const double x = number(k, v, v);
        if (positive && x < 0.0) bad(k, v, "must be >= 0");
        c.sensors.*ch.*f = x;
      };
    };
    const auto vec_field = [ch = ch](fusion::Vec3 ChannelModel::*f) -> Setter {
      return [ch, f](SimConfig& c, std::string_view k, std::string_view v) {
        c.sensors.*ch.*f = vec3(k, v);
      };
    };
    t.emplace_back(keys[0], scalar_field(&ChannelModel::noise_density, true));
    t.emplace_back(keys[1], vec_field(&ChannelModel::bias));
    t.emplace_back(keys[2], scalar_field(&ChannelModel::bias_walk, true));
    t.emplace_back(keys[3], vec_field(&ChannelModel::scale_error));
    t.emplace_back(keys[4], vec_field(&ChannelModel::misalignment_rad));
    t.emplace_back(keys[5], scalar_field(&ChannelModel::lsb, true));
    t.emplace_back(keys[6], scalar_field(&ChannelModel::range, true));
    // Row-major, nine comma-separated numbers; a singular matrix would lose a direction.
    t.emplace_back(keys[7], [ch = ch](SimConfig& c, std::string_view k, std::string_view v) {
      const auto e = numbers(k, v, 9);
      fusion::Mat3 m;
      for (std::size_t i = 0; i < 9; ++i)
        m.m[i / 3][i % 3] = e[i];
      if (std::abs(fusion::determinant(m)) < 1e-6) bad(k, v, "matrix is singular");
      (c.sensors.*ch).matrix = m;
    });
  }
}

/// When a sensor fault starts, s (>= 0).
Setter fault_time(double SensorFaults::*when) {
  return [when](SimConfig& c, std::string_view k, std::string_view v) {
    const double t = number(k, v, v);
    if (t < 0.0) bad(k, v, "must be >= 0 s");
    c.sensors.faults.*when = t;
  };
}

std::vector<std::pair<std::string_view, Setter>> make_table() {
  std::vector<std::pair<std::string_view, Setter>> t = {
      {"motion",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         const auto m = parse_motion(v);
         if (!m) bad(k, v, "expected static, rotation, sine, coning, random or vehicle");
         c.motion = *m;
       }},
      {"rate",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         c.rate_hz = number(k, v, v);
         if (!(c.rate_hz > 0.0 && c.rate_hz <= 1e6)) bad(k, v, "must be in (0, 1e6] Hz");
       }},
      {"duration",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         c.duration_s = number(k, v, v);
         if (*c.duration_s < 0.0) bad(k, v, "must be >= 0 s");
       }},
      {"seed",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         std::uint64_t s = 0;
         const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), s);
         if (v.empty() || ec != std::errc() || p != v.data() + v.size())
           bad(k, v, "not a non-negative integer");
         c.seed = s;
       }},
      {"noise",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         if (v == "none") {
           c.sensors = SensorModel::ideal();
         } else if (v == "default") {
           c.sensors = SensorModel::consumer_mems();
         } else {
           bad(k, v, "expected none or default");
         }
         c.noise_name = std::string(v);
       }},
      {"mag",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         if (v == "1" || v == "true" || v == "on") {
           c.with_mag = true;
         } else if (v == "0" || v == "false" || v == "off") {
           c.with_mag = false;
         } else {
           bad(k, v, "expected 0 or 1");
         }
       }},
      {"yaw_deg", motion_scalar(&MotionParams::yaw_deg)},
      {"pitch_deg", motion_scalar(&MotionParams::pitch_deg)},
      {"roll_deg", motion_scalar(&MotionParams::roll_deg)},
      {"rate_dps", motion_scalar(&MotionParams::rate_dps)},
      {"axis", motion_vec(&MotionParams::axis)},
      {"amplitude_deg", motion_vec(&MotionParams::amplitude_deg)},
      {"frequency_hz", motion_vec(&MotionParams::frequency_hz)},
      {"cone_deg", motion_scalar(&MotionParams::cone_deg)},
      {"cone_hz", motion_scalar(&MotionParams::cone_hz)},
      {"rms_dps", motion_scalar(&MotionParams::rms_dps)},
      {"bandwidth_hz", motion_scalar(&MotionParams::bandwidth_hz)},
      {"size_m",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         const auto xy = numbers(k, v, 2);
         c.motion_params.size_m = {xy[0], xy[1], 0.0};
       }},
      {"lap_s", motion_scalar(&MotionParams::lap_s)},
      {"speed_mod", motion_scalar(&MotionParams::speed_mod)},
      {"speed_mod_period_s", motion_scalar(&MotionParams::speed_mod_period_s)},
      {"vibration_mps2", motion_scalar(&MotionParams::vibration_mps2)},
      {"vibration_hz", motion_scalar(&MotionParams::vibration_hz)},
      {"vibration_dps", motion_scalar(&MotionParams::vibration_dps)},
      {"stand_s", motion_scalar(&MotionParams::stand_s)},
      {"pull_away_s", motion_scalar(&MotionParams::pull_away_s)},
      {"field_ut", scalar(&SimConfig::field, &FieldModel::magnitude_ut)},
      {"inclination_deg", scalar(&SimConfig::field, &FieldModel::inclination_deg)},
      {"declination_deg", scalar(&SimConfig::field, &FieldModel::declination_deg)},
      {"jitter_s", scalar(&SimConfig::sensors, &SensorModel::jitter_s)},
      {"drop_probability", scalar(&SimConfig::sensors, &SensorModel::drop_probability)},
      // Faults the sensor develops (docs/simulation.md "Sensor faults").
      {"gyro_bias_step",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         c.sensors.faults.gyro_bias_step = vec3(k, v);
         if (c.sensors.faults.gyro_bias_step_s < 0.0) c.sensors.faults.gyro_bias_step_s = 0.0;
       }},
      {"gyro_bias_step_s", fault_time(&SensorFaults::gyro_bias_step_s)},
      {"gyro_stuck",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         if (v != "x" && v != "y" && v != "z") bad(k, v, "expected x, y or z");
         c.sensors.faults.gyro_stuck_axis = v[0] - 'x';
         if (c.sensors.faults.gyro_stuck_s < 0.0) c.sensors.faults.gyro_stuck_s = 0.0;
       }},
      {"gyro_stuck_s", fault_time(&SensorFaults::gyro_stuck_s)},
      {"dropout_s",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         const auto w = numbers(k, v, 2);
         if (!(w[0] >= 0.0 && w[0] <= w[1])) bad(k, v, "expected start,end with 0 <= start <= end");
         c.sensors.faults.dropout_start_s = w[0];
         c.sensors.faults.dropout_end_s = w[1];
       }},
      // One disturbance: its field, its window (start,end; default the whole run), its frame.
      {"disturbance_ut",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         c.field.disturbances.back().field_ut = vec3(k, v);
       }},
      {"disturbance_s",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         const auto w = numbers(k, v, 2);
         if (!(w[0] <= w[1])) bad(k, v, "start must not be after end");
         c.field.disturbances.back().start_s = w[0];
         c.field.disturbances.back().end_s = w[1];
       }},
      {"disturbance_frame",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         if (v == "earth") {
           c.field.disturbances.back().frame = FieldDisturbance::Frame::kEarth;
         } else if (v == "sensor") {
           c.field.disturbances.back().frame = FieldDisturbance::Frame::kSensor;
         } else {
           bad(k, v, "expected earth or sensor");
         }
       }},
      {"mag_every",
       [](SimConfig& c, std::string_view k, std::string_view v) {
         const double n = number(k, v, v);
         if (!(n >= 1.0 && n <= 1e6 && n == std::floor(n))) bad(k, v, "must be an integer >= 1");
         c.mag_every = static_cast<unsigned>(n);
       }},
  };
  add_channel_keys(t);
  return t;
}

const std::vector<std::pair<std::string_view, Setter>>& table() {
  static const std::vector<std::pair<std::string_view, Setter>> t = make_table();
  return t;
}

}  // namespace

const std::vector<std::string_view>& sim_option_names() {
  static const std::vector<std::string_view> names = [] {
    std::vector<std::string_view> n;
    for (const auto& [k, s] : table())
      n.push_back(k);
    return n;
  }();
  return names;
}

void apply_sim_options(SimConfig& config,
                       const std::vector<std::pair<std::string, std::string>>& options) {
  const auto find = [](std::string_view key) -> const Setter* {
    for (const auto& [k, s] : table())
      if (k == key) return &s;
    return nullptr;
  };
  bool disturbance = false;
  for (const auto& [k, v] : options) {
    if (!find(k)) {
      std::string list;
      for (const auto n : sim_option_names())
        list += fmt::format("{}{}", list.empty() ? "" : ", ", n);
      bad(k, v, fmt::format("unknown option (known: {})", list));
    }
    disturbance = disturbance || k.rfind("disturbance_", 0) == 0;
  }
  for (const auto& [k, v] : options)
    if (k == "noise") (*find(k))(config, k, v);
  if (disturbance) {
    config.field.disturbances.push_back(
        {0.0, std::numeric_limits<double>::infinity(), {}, FieldDisturbance::Frame::kEarth});
  }
  for (const auto& [k, v] : options)
    if (k != "noise") (*find(k))(config, k, v);
}

}  // namespace quatd::sim
