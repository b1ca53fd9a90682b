// SPDX-License-Identifier: MIT
// Commands are parsed strictly (unknown keys and wrong types are errors that name the key),
// because a typo such as "fromat" silently ignored would give a client a stream it did not
// ask for. Records are formatted with fmt, whose shortest round-trip doubles keep every bit
// of the filter's output.
#include "quatd/daemon/protocol.hpp"

#include <cmath>
#include <initializer_list>
#include <iterator>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/extras.hpp"
#include "quatd/client/record.hpp"

namespace quatd::daemon {
namespace {

using nlohmann::json;
using Unexpected = tl::unexpected<std::string>;

std::string extra_names_text() {
  std::string out;
  for (std::size_t i = 0; i < client::kExtras.size(); ++i) {
    if (i > 0) out += i + 1 == client::kExtras.size() ? " or " : ", ";
    out += client::kExtras[i].name;
  }
  return out;
}

std::optional<std::string> check_keys(const json& j, std::string_view cmd,
                                      std::initializer_list<std::string_view> known) {
  for (const auto& [key, value] : j.items()) {
    if (key == "cmd") continue;
    bool ok = false;
    for (const auto k : known)
      ok = ok || key == k;
    if (!ok) return fmt::format("{}: unknown key '{}'", cmd, key);
  }
  return std::nullopt;
}

std::optional<std::string> get_string(const json& j, std::string_view cmd, const char* key,
                                      std::string& out) {
  if (!j.contains(key)) return std::nullopt;
  if (!j[key].is_string()) return fmt::format("{}: '{}' must be a string", cmd, key);
  out = j[key].get<std::string>();
  return std::nullopt;
}

tl::expected<Command, std::string> parse_watch(const json& j) {
  if (auto e = check_keys(j, "watch",
                          {"enable", "format", "encoding", "rate", "frame", "body", "extras",
                           "triggers", "source", "transport"}))
    return Unexpected(*e);
  WatchCommand w;
  if (j.contains("enable")) {
    if (!j["enable"].is_boolean()) return Unexpected("watch: 'enable' must be true or false");
    w.enable = j["enable"].get<bool>();
  }
  std::string s;
  if (j.contains("format")) {
    if (auto e = get_string(j, "watch", "format", s)) return Unexpected(*e);
    if (s == "quaternion") {
      w.format = Format::kQuaternion;
    } else if (s == "matrix") {
      w.format = Format::kMatrix;
    } else if (s == "euler") {
      w.format = Format::kEuler;
    } else if (s == "raw") {
      w.format = Format::kRaw;
    } else {
      return Unexpected(
          fmt::format("watch: unknown format '{}' (expected quaternion, matrix, euler or raw)", s));
    }
  }
  if (j.contains("encoding")) {
    if (auto e = get_string(j, "watch", "encoding", s)) return Unexpected(*e);
    if (s == "json") {
      w.encoding = Encoding::kJson;
    } else if (s == "binary") {
      w.encoding = Encoding::kBinary;
    } else {
      return Unexpected(fmt::format("watch: unknown encoding '{}' (expected json or binary)", s));
    }
  }
  if (j.contains("rate")) {
    const json& r = j["rate"];
    if (!r.is_number()) return Unexpected("watch: 'rate' must be a number (Hz)");
    const double hz = r.get<double>();
    static_assert(kMaxWatchRateHz == 1e6, "the message below spells it");
    if (!std::isfinite(hz) || hz < 0.0 || hz > kMaxWatchRateHz ||
        (hz > 0.0 && hz < kMinWatchRateHz))
      return Unexpected(fmt::format(
          "watch: 'rate' {} out of range: 0 (every sample) or [{}, 1e6] Hz", hz, kMinWatchRateHz));
    w.rate_hz = hz;
  }
  if (j.contains("frame")) {
    if (auto e = get_string(j, "watch", "frame", s)) return Unexpected(*e);
    w.frame = parse_earth_frame(s);
    if (!w.frame)
      return Unexpected(fmt::format("watch: unknown frame '{}' (expected ENU, NED or NWU)", s));
  }
  if (j.contains("body")) {
    if (auto e = get_string(j, "watch", "body", s)) return Unexpected(*e);
    w.body = parse_body_frame(s);
    if (!w.body)
      return Unexpected(fmt::format("watch: unknown body '{}' (expected FLU or FRD)", s));
  }
  if (j.contains("source")) {
    w.source.emplace();
    if (auto e = get_string(j, "watch", "source", *w.source)) return Unexpected(*e);
  }
  if (j.contains("triggers")) {
    if (!j["triggers"].is_boolean()) return Unexpected("watch: 'triggers' must be true or false");
    w.triggers = j["triggers"].get<bool>();
  }
  if (j.contains("transport")) {
    if (auto e = get_string(j, "watch", "transport", s)) return Unexpected(*e);
    if (s == "shm") {
      w.transport = StreamTransport::kShm;
    } else if (s != "socket") {
      return Unexpected(fmt::format("watch: unknown transport '{}' (expected socket or shm)", s));
    }
  }
  if (w.transport == StreamTransport::kShm) {
    // The ring's slots hold binary frames; JSON lines have no fixed size to give them.
    if (w.encoding == Encoding::kJson)
      return Unexpected("watch: transport 'shm' carries binary frames only (encoding 'json')");
    w.encoding = Encoding::kBinary;
  }
  if (j.contains("extras")) {
    const json& x = j["extras"];
    if (!x.is_array()) return Unexpected("watch: 'extras' must be an array of names");
    for (const json& name : x) {
      const auto e = name.is_string() ? client::parse_extra(name.get<std::string>()) : std::nullopt;
      if (!e)
        return Unexpected(
            fmt::format("watch: unknown extra {} (expected {})", name.dump(), extra_names_text()));
      w.extras |= client::extra_bit(*e);
    }
  }
  return w;
}

void append_number(std::string& out, double v) {
  if (std::isfinite(v)) {
    fmt::format_to(std::back_inserter(out), "{}", v);
  } else {
    out += "null";
  }
}

void append_array(std::string& out, std::initializer_list<double> values) {
  out += '[';
  bool first = true;
  for (const double v : values) {
    if (!first) out += ',';
    first = false;
    append_number(out, v);
  }
  out += ']';
}

client::FrameFormat frame_format(Format f) {
  switch (f) {
    case Format::kQuaternion:
      return client::FrameFormat::kQuaternion;
    case Format::kMatrix:
      return client::FrameFormat::kMatrix;
    case Format::kEuler:
      return client::FrameFormat::kEuler;
    case Format::kRaw:
      return client::FrameFormat::kRaw;
  }
  return client::FrameFormat::kQuaternion;
}

}  // namespace

std::string_view to_string(Format f) noexcept {
  switch (f) {
    case Format::kQuaternion:
      return "quaternion";
    case Format::kMatrix:
      return "matrix";
    case Format::kEuler:
      return "euler";
    case Format::kRaw:
      return "raw";
  }
  return "quaternion";
}

std::string_view to_string(Encoding e) noexcept {
  return e == Encoding::kBinary ? "binary" : "json";
}

// The bound is the filter's (fusion::Params::max_speed_m_s): beyond it no car drives.
tl::expected<Command, std::string> parse_aid(const json& j) {
  if (auto e = check_keys(j, "aid", {"speed"})) return Unexpected(*e);
  if (!j.contains("speed") || !j["speed"].is_number())
    return Unexpected("aid: 'speed' must be a number (m/s, forward along sensor x)");
  const double v = j["speed"].get<double>();
  if (!std::isfinite(v) || std::abs(v) > 150.0)
    return Unexpected(fmt::format("aid: 'speed' {} out of range [-150, 150] m/s", v));
  return AidCommand{v};
}

tl::expected<Command, std::string> parse_get(const json& j) {
  if (auto e = check_keys(j, "get", {"at", "clock"})) return Unexpected(*e);
  if (!j.contains("at") || !j["at"].is_number())
    return Unexpected("get: 'at' must be a number (seconds, on the records' t clock or UTC)");
  const double at = j["at"].get<double>();
  if (!std::isfinite(at) || std::abs(at) > kMaxGetAtS)
    return Unexpected(fmt::format("get: 'at' {} out of range [-9e9, 9e9] s", at));
  GetCommand g;
  // Whole seconds apart from the fraction: a UTC instant (1.7e9 s) times 1e9 would round to
  // 256 ns in a double.
  const double whole = std::floor(at);
  g.at_ns = static_cast<std::int64_t>(whole) * 1'000'000'000 + std::llround((at - whole) * 1e9);
  if (j.contains("clock")) {
    std::string s;
    if (auto e = get_string(j, "get", "clock", s)) return Unexpected(*e);
    if (s == "utc") {
      g.utc = true;
    } else if (s != "t") {
      return Unexpected(fmt::format("get: unknown clock '{}' (expected t or utc)", s));
    }
  }
  return g;
}

tl::expected<Command, std::string> parse_command(std::string_view line) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::parse_error& e) {
    return Unexpected(fmt::format("not a JSON object: parse error at byte {}", e.byte));
  } catch (const json::exception&) {
    // Valid syntax the parser still refuses (a number beyond a double, 1e309): a client's line
    // must never escape as an exception, which would stop the daemon.
    return Unexpected("not a JSON object: a number is out of range");
  }
  if (!j.is_object()) return Unexpected("not a JSON object");
  if (!j.contains("cmd")) return Unexpected("missing 'cmd'");
  if (!j["cmd"].is_string()) return Unexpected("'cmd' must be a string");
  const std::string cmd = j["cmd"].get<std::string>();
  if (cmd == "watch") return parse_watch(j);
  if (cmd == "poll" || cmd == "status" || cmd == "reset" || cmd == "tare") {
    if (auto e = check_keys(j, cmd, {})) return Unexpected(*e);
    if (cmd == "poll") return PollCommand{};
    if (cmd == "status") return StatusCommand{};
    if (cmd == "reset") return ResetCommand{};
    return TareCommand{};
  }
  if (cmd == "set_heading") {
    if (auto e = check_keys(j, cmd, {"deg", "frame"})) return Unexpected(*e);
    if (!j.contains("deg") || !j["deg"].is_number())
      return Unexpected("set_heading: 'deg' must be a number (degrees)");
    const double deg = j["deg"].get<double>();
    if (!std::isfinite(deg) || std::abs(deg) > 360.0)
      return Unexpected(fmt::format("set_heading: 'deg' {} out of range [-360, 360]", deg));
    SetHeadingCommand h{deg, std::nullopt};
    if (j.contains("frame")) {
      std::string s;
      if (auto e = get_string(j, "set_heading", "frame", s)) return Unexpected(*e);
      h.frame = parse_earth_frame(s);
      if (!h.frame)
        return Unexpected(
            fmt::format("set_heading: unknown frame '{}' (expected ENU, NED or NWU)", s));
    }
    return h;
  }
  if (cmd == "aid") return parse_aid(j);
  if (cmd == "get") return parse_get(j);
  return Unexpected(fmt::format(
      "unknown cmd '{}' (expected watch, poll, get, status, reset, set_heading, tare or aid)",
      cmd));
}

std::string_view command_name(const Command& c) noexcept {
  static constexpr std::array<std::string_view, 8> kNames{"watch",       "poll", "status", "reset",
                                                          "set_heading", "tare", "aid",    "get"};
  static_assert(kNames.size() == std::variant_size_v<Command>);
  return kNames[c.index()];
}

bool is_control(const Command& c) noexcept {
  return std::holds_alternative<ResetCommand>(c) || std::holds_alternative<SetHeadingCommand>(c) ||
         std::holds_alternative<TareCommand>(c) || std::holds_alternative<AidCommand>(c);
}

std::string version_line(std::string_view release) {
  return json{{"class", "VERSION"}, {"release", release}, {"proto", kProtocolVersion}}.dump() +
         "\n";
}

std::string error_line(std::string_view message) {
  // dump() with replacement: a client's invalid UTF-8 quoted back must not throw.
  return json{{"class", "ERROR"}, {"message", message}}.dump(-1, ' ', false,
                                                             json::error_handler_t::replace) +
         "\n";
}

namespace {
json watch_json(bool enable, const StreamSettings& s, std::string_view source) {
  json j{{"class", "WATCH"}, {"enable", enable}};
  if (enable) {
    if (!source.empty()) j["source"] = std::string(source);
    j["format"] = to_string(s.format);
    j["encoding"] = to_string(s.encoding);
    j["rate"] = s.rate_hz;
    j["frame"] = to_string(s.frame);
    j["body"] = to_string(s.body);
    // Only when asked for: the answer to a watch without extras stays as it always was.
    if (s.extras != 0) {
      json names = json::array();
      for (std::size_t i = 0; i < client::kExtras.size(); ++i)
        if ((s.extras >> i) & 1u) names.push_back(client::kExtras[i].name);
      j["extras"] = names;
    }
    if (s.triggers) j["triggers"] = true;
  }
  return j;
}
}  // namespace

std::string watch_line(bool enable, const StreamSettings& s, std::string_view source) {
  return watch_json(enable, s, source).dump() + "\n";
}

std::string watch_line(const StreamSettings& s, std::string_view source,
                       const RingDescription& ring) {
  json j = watch_json(true, s, source);
  j["transport"] = "shm";
  j["ring"] = {{"version", ring.version},       {"header_size", ring.header_size},
               {"slots", ring.slots},           {"slot_size", ring.slot_size},
               {"frame_size", ring.frame_size}, {"start", ring.start}};
  return j.dump() + "\n";
}

std::string flags_json(std::uint16_t flags) {
  std::string out = "[";
  bool first = true;
  for (const std::string_view name : client::flag_names(flags)) {
    if (!first) out += ',';
    first = false;
    out += '"';
    out += name;
    out += '"';
  }
  out += ']';
  return out;
}

std::size_t extra_values(const Snapshot& snap, OutputFrames frames, std::uint32_t mask,
                         std::int64_t publish_ns, std::span<double> out) noexcept {
  using client::Extra;
  const double nan = std::nan("");
  std::size_t n = 0;
  const auto put = [&](std::initializer_list<double> values) {
    for (const double v : values)
      if (n < out.size()) out[n++] = v;
  };
  for (std::size_t i = 0; i < client::kExtras.size(); ++i) {
    if (!((mask >> i) & 1u)) continue;
    switch (static_cast<Extra>(i)) {
      case Extra::kRate: {
        const fusion::Vec3 w = body_vector_in(frames, snap.rate, snap.tared);
        put({w.x, w.y, w.z});
        break;
      }
      case Extra::kLinAcc: {
        const fusion::Vec3 a = body_vector_in(frames, snap.lin_acc_body, snap.tared);
        put({a.x, a.y, a.z});
        break;
      }
      case Extra::kLinAccEarth: {
        const fusion::Vec3 a = frames.earth == EarthFrame::kEnu
                                   ? snap.lin_acc_enu
                                   : fusion::rotate(enu_to(frames.earth), snap.lin_acc_enu);
        put({a.x, a.y, a.z});
        break;
      }
      case Extra::kUtc:
        put({snap.utc_ns ? static_cast<double>(*snap.utc_ns) * 1e-9 : nan});
        break;
      case Extra::kCov: {
        // diag(tilt, tilt, heading): the same in ENU, NED and NWU, which only swap and flip
        // the horizontal axes and flip the vertical one (C P Cᵀ = P).
        const auto c = snap.uncertainty.covariance_enu();
        for (const double v : c)
          put({v});
        break;
      }
      case Extra::kLatency:
        // Only a sample on the host's clock has a publication delay to measure.
        put({snap.utc_ns ? static_cast<double>(publish_ns - snap.raw.t_ns) * 1e-9 : nan});
        break;
    }
  }
  return n;
}

std::string encode_record(const Snapshot& snap, const EncodeOptions& o) {
  const Format format = o.format;
  std::uint16_t flags = snap.flags | o.extra_flags;
  // A record that is no longer fresh describes an estimate nobody should act on.
  if (flags & client::kFlagStale)
    flags &= static_cast<std::uint16_t>(~(client::kFlagAttitudeValid | client::kFlagHeadingValid));
  const OutputFrames frames{o.frame, o.body};
  const fusion::Quaternion q = orientation_in(frames, snap.q, snap.tared);
  std::array<double, client::kMaxExtraValues> extras{};
  const std::size_t n_extras = extra_values(snap, frames, o.extras, o.publish_ns, extras);
  const drivers::Sample& r = snap.raw;
  if (o.encoding == Encoding::kBinary) {
    client::Frame f;
    f.format = frame_format(format);
    f.flags = flags;
    f.seq = snap.seq;
    f.t_ns = r.t_ns;
    f.extras = o.extras;
    f.extra_values = extras;
    f.extra_count = n_extras;
    switch (format) {
      case Format::kQuaternion:
        f.values = {q.w, q.x, q.y, q.z};
        break;
      case Format::kMatrix: {
        const fusion::Mat3 m = fusion::to_matrix(q);
        for (int i = 0; i < 9; ++i)
          f.values[static_cast<std::size_t>(i)] = m.m[i / 3][i % 3];
        break;
      }
      case Format::kEuler: {
        const auto e = fusion::to_euler(q);
        f.values = {e.yaw, e.pitch, e.roll};
        break;
      }
      case Format::kRaw: {
        const double nan = std::nan("");
        const fusion::Vec3 m = r.mag.value_or(fusion::Vec3{nan, nan, nan});
        f.values = {r.gyro.x, r.gyro.y, r.gyro.z, r.accel.x, r.accel.y, r.accel.z, m.x, m.y, m.z};
        break;
      }
    }
    std::string out(client::encoded_size(f), '\0');
    client::encode_frame(
        f, std::span<std::uint8_t>(reinterpret_cast<std::uint8_t*>(out.data()), out.size()));
    return out;
  }

  std::string out;
  out.reserve(192);
  const double t_s = static_cast<double>(r.t_ns) * 1e-9;
  // Source names are checked at start (letters, digits, '_', '-'): no escaping needed.
  const auto source_field = [&] {
    if (o.source.empty()) return;
    out += R"(,"source":")";
    out += o.source;
    out += '"';
  };
  if (format == Format::kRaw) {
    fmt::format_to(std::back_inserter(out), R"({{"class":"SAMPLE","seq":{})", snap.seq);
    source_field();
    out += R"(,"t":)";
    append_number(out, t_s);
    out += R"(,"g":)";
    append_array(out, {r.gyro.x, r.gyro.y, r.gyro.z});
    out += R"(,"a":)";
    append_array(out, {r.accel.x, r.accel.y, r.accel.z});
    if (r.mag) {
      out += R"(,"m":)";
      append_array(out, {r.mag->x, r.mag->y, r.mag->z});
    }
    if (r.temp_c) {
      out += R"(,"temp":)";
      append_number(out, *r.temp_c);
    }
  } else {
    if (o.json_head.empty()) {
      fmt::format_to(std::back_inserter(out), R"({{"class":"ORIENTATION","seq":{})", snap.seq);
    } else {
      out += o.json_head;
    }
    source_field();
    out += R"(,"t":)";
    append_number(out, t_s);
    if (format == Format::kQuaternion) {
      out += R"(,"q":)";
      append_array(out, {q.w, q.x, q.y, q.z});
    } else if (format == Format::kMatrix) {
      const fusion::Mat3 m = fusion::to_matrix(q);
      out += R"(,"R":)";
      append_array(out, {m.m[0][0], m.m[0][1], m.m[0][2], m.m[1][0], m.m[1][1], m.m[1][2],
                         m.m[2][0], m.m[2][1], m.m[2][2]});
    } else {
      const auto e = fusion::to_euler(q);
      out += R"(,"euler":)";
      append_array(out, {e.yaw, e.pitch, e.roll});
    }
  }
  std::size_t at = 0;
  for (std::size_t i = 0; i < client::kExtras.size(); ++i) {
    if (!((o.extras >> i) & 1u)) continue;
    const auto& [name, width] = client::kExtras[i];
    fmt::format_to(std::back_inserter(out), R"(,"{}":)", name);
    if (width == 1) {
      append_number(out, extras[at]);
    } else {
      out += '[';
      for (std::size_t k = 0; k < width; ++k) {
        if (k > 0) out += ',';
        append_number(out, extras[at + k]);
      }
      out += ']';
    }
    at += width;
  }
  out += R"(,"flags":)";
  out += flags_json(flags);
  out += "}\n";
  return out;
}

namespace {
std::string marked_answer(const Snapshot& snap, const EncodeOptions& options,
                          std::string_view mark) {
  EncodeOptions o = options;
  o.encoding = Encoding::kJson;
  std::string out = encode_record(snap, o);
  // Every JSON record ends in "}\n".
  out.insert(out.size() - 2, mark);
  return out;
}
}  // namespace

std::string poll_answer(const Snapshot& snap, const EncodeOptions& options) {
  return marked_answer(snap, options, R"(,"poll":true)");
}

std::string get_answer(const Snapshot& snap, const EncodeOptions& options) {
  return marked_answer(snap, options, R"(,"get":true)");
}

std::string trigger_record(std::string_view name, std::uint64_t seq, std::int64_t t_ns,
                           const tl::expected<Snapshot, std::string>& at,
                           const EncodeOptions& options) {
  json head{{"class", "TRIGGER"}, {"name", name}, {"seq", seq}};
  if (!at) {
    if (!options.source.empty()) head["source"] = std::string(options.source);
    head["t"] = static_cast<double>(t_ns) * 1e-9;
    head["error"] = at.error();
    return head.dump() + "\n";
  }
  std::string head_text = head.dump();
  head_text.pop_back();  // '}': the record's fields follow
  EncodeOptions o = options;
  o.encoding = Encoding::kJson;
  if (o.format == Format::kRaw) o.format = Format::kQuaternion;
  o.json_head = head_text;
  return encode_record(*at, o);
}

}  // namespace quatd::daemon
