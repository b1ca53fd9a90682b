// SPDX-License-Identifier: MIT
// Each key is read by a typed getter that knows the key's full dotted name, so every message
// can start with it; tables are checked against their known keys after reading.
#include "quatd/daemon/config.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "quatd/fusion/param_table.hpp"
#include "quatd/recording/unique_fd.hpp"

namespace quatd::daemon {
namespace {

[[noreturn]] void fail(std::string_view key, const std::string& what) {
  throw ConfigError(fmt::format("{}: {}", key, what));
}

class Section {
 public:
  Section(const toml::table* table, std::string name) : table_(table), name_(std::move(name)) {}

  [[nodiscard]] std::string key(std::string_view k) const { return fmt::format("{}.{}", name_, k); }
  [[nodiscard]] const toml::node* node(std::string_view k) {
    seen_.insert(std::string(k));
    return table_ ? table_->get(k) : nullptr;
  }

  void get(std::string_view k, std::string& out) {
    if (const auto* n = node(k)) {
      if (!n->is_string()) fail(key(k), "expected a string");
      out = *n->value<std::string>();
    }
  }
  void get(std::string_view k, bool& out) {
    if (const auto* n = node(k)) {
      if (!n->is_boolean()) fail(key(k), "expected true or false");
      out = *n->value<bool>();
    }
  }
  static double number(const toml::node& n, const std::string& key_name) {
    if (n.is_integer()) return static_cast<double>(*n.value<std::int64_t>());
    if (n.is_floating_point()) return *n.value<double>();
    fail(key_name, "expected a number");
  }
  void get(std::string_view k, double& out, double min, double max) {
    if (const auto* n = node(k)) {
      const double v = number(*n, key(k));
      if (!std::isfinite(v) || v < min || v > max)
        fail(key(k), fmt::format("{} is out of range [{}, {}]", v, min, max));
      out = v;
    }
  }
  template <class Int>
  void get_int(std::string_view k, Int& out, std::int64_t min, std::int64_t max) {
    if (const auto* n = node(k)) {
      if (!n->is_integer()) fail(key(k), "expected an integer");
      const std::int64_t v = *n->value<std::int64_t>();
      if (v < min || v > max) fail(key(k), fmt::format("{} is out of range [{}, {}]", v, min, max));
      out = static_cast<Int>(v);
    }
  }
  std::optional<std::vector<double>> numbers(std::string_view k, std::size_t count) {
    const auto* n = node(k);
    if (!n) return std::nullopt;
    const auto* arr = n->as_array();
    if (!arr || arr->size() != count)
      fail(key(k), fmt::format("expected an array of {} numbers", count));
    std::vector<double> v;
    for (const auto& e : *arr) {
      const double x = number(e, key(k));
      if (!std::isfinite(x)) fail(key(k), "values must be finite");
      v.push_back(x);
    }
    return v;
  }
  void get(std::string_view k, fusion::Vec3& out) {
    if (auto v = numbers(k, 3)) out = {(*v)[0], (*v)[1], (*v)[2]};
  }
  void get(std::string_view k, fusion::Mat3& out) {
    if (auto v = numbers(k, 9)) {
      fusion::Mat3 m;
      for (int i = 0; i < 9; ++i)
        m.m[i / 3][i % 3] = (*v)[static_cast<std::size_t>(i)];
      if (std::abs(fusion::determinant(m)) < 1e-9) fail(key(k), "matrix is singular");
      out = m;
    }
  }
  void get(std::string_view k, std::vector<std::string>& out) {
    const auto* n = node(k);
    if (!n) return;
    const auto* arr = n->as_array();
    if (!arr) fail(key(k), "expected an array of strings");
    out.clear();
    for (const auto& e : *arr) {
      if (!e.is_string()) fail(key(k), "expected an array of strings");
      out.push_back(*e.value<std::string>());
    }
  }
  template <class Id>
  void get_ids(std::string_view k, std::vector<Id>& out) {
    const auto* n = node(k);
    if (!n) return;
    const auto* arr = n->as_array();
    if (!arr) fail(key(k), "expected an array of integers");
    out.clear();
    for (const auto& e : *arr) {
      if (!e.is_integer() || *e.value<std::int64_t>() < 0 ||
          *e.value<std::int64_t>() > std::numeric_limits<std::uint32_t>::max())
        fail(key(k), "expected an array of non-negative integers");
      out.push_back(static_cast<Id>(*e.value<std::int64_t>()));
    }
  }
  void check_unknown() const {
    if (!table_) return;
    for (const auto& [k, v] : *table_) {
      if (!seen_.count(std::string(k.str()))) fail(key(k.str()), "unknown key");
    }
  }

 private:
  const toml::table* table_;
  std::string name_;
  std::set<std::string> seen_;
};

mode_t parse_mode(const toml::node& n, const std::string& key) {
  if (n.is_integer()) {
    const auto v = *n.value<std::int64_t>();
    if (v < 0 || v > 07777) fail(key, fmt::format("{:o} is not a file mode", v));
    return static_cast<mode_t>(v);
  }
  if (!n.is_string()) fail(key, "expected an octal string such as \"0660\"");
  return parse_octal_mode(*n.value<std::string>(), key);
}

constexpr const char* kSensorKeys[] = {"gyro_bias", "accel_offset", "accel_matrix", "mag_hard_iron",
                                       "mag_soft_iron"};

// The whole of a configuration or calibration file. O_NONBLOCK: opening a FIFO for reading
// would otherwise wait for a writer, and a reload runs in the daemon's loop. A directory opens
// fine and reads as nothing (an empty, i.e. all default, configuration), so only a regular
// file is taken.
std::string read_regular_file(const std::string& path, const char* what) {
  const auto fail_read = [&](const std::string& why) {
    return ConfigError(fmt::format("{} '{}': cannot be read: {}", what, path, why));
  };
  const recording::UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC),
                               true);
  if (fd.get() < 0) throw fail_read(std::strerror(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw fail_read(std::strerror(errno));
  if (!S_ISREG(st.st_mode)) {
    throw fail_read(S_ISDIR(st.st_mode) ? "a directory, not a regular file" : "not a regular file");
  }
  std::string text;
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw fail_read(std::strerror(errno));
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  return text;
}

/// A `mounting` key: a unit quaternion [w, x, y, z], sensor → body.
std::optional<fusion::Quaternion> read_mounting(Section& s) {
  auto v = s.numbers("mounting", 4);
  if (!v) return std::nullopt;
  const fusion::Quaternion q{(*v)[0], (*v)[1], (*v)[2], (*v)[3]};
  const double n = fusion::norm(q);
  if (std::abs(n - 1.0) > 1e-6)
    fail(s.key("mounting"), fmt::format("not a unit quaternion (norm {})", n));
  return fusion::normalized(q);
}

/// The keys of a [calibration] table; returns whether any sensor key was given. The soft
/// iron must be symmetric positive definite: it is the inverse square root of the ellipsoid's
/// shape, which a non-symmetric matrix would also rotate.
bool read_calibration(Section& s, Calibration& c, std::string& quality_json) {
  if (auto m = read_mounting(s)) c.mounting = *m;
  s.get("gyro_bias", c.gyro_bias);
  s.get("accel_offset", c.accel_offset);
  s.get("accel_matrix", c.accel_matrix);
  s.get("mag_hard_iron", c.mag_hard_iron);
  s.get("mag_soft_iron", c.mag_soft_iron);
  if (s.node("mag_soft_iron")) {
    const fusion::Mat3& m = c.mag_soft_iron;
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (std::abs(m(i, j) - m(j, i)) > 1e-9 * (std::abs(m(i, j)) + std::abs(m(j, i)) + 1.0))
          fail(s.key("mag_soft_iron"),
               fmt::format("matrix is not symmetric (row {} column {} is {}, row {} column {} is "
                           "{}); a soft-iron matrix is symmetric (recompute it with quatctl "
                           "calibrate)",
                           i + 1, j + 1, m(i, j), j + 1, i + 1, m(j, i)));
    // Sylvester: the leading minors of a symmetric positive-definite matrix are positive.
    const double m1 = m(0, 0), m2 = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    if (!(m1 > 0.0 && m2 > 0.0 && fusion::determinant(m) > 0.0))
      fail(s.key("mag_soft_iron"), "matrix is not positive definite");
  }
  if (const auto* q = s.node("quality")) {
    if (!q->is_table()) fail(s.key("quality"), "expected a table ([calibration.quality])");
    std::ostringstream json;
    json << toml::json_formatter(*q->as_table());
    quality_json = json.str();
  }
  bool any = false;
  for (const char* k : kSensorKeys)
    any = any || s.node(k) != nullptr;
  return any;
}

/// The keys of one [source] / [[source]] table; a given but empty uri is an error here (an
/// absent one is reported by validate(), after the flags).
SourceSpec read_source(Section& s) {
  SourceSpec src;
  s.get("name", src.name);
  if (s.node("name"))
    if (auto why = bad_source_name(src.name))
      fail(s.key("name"), fmt::format("source name '{}' {}", src.name, *why));
  s.get("uri", src.uri);
  src.mounting = read_mounting(s);
  s.get("calibration_file", src.calibration_file);
  if (s.node("calibration_file") && src.calibration_file.empty())
    fail(s.key("calibration_file"), "must not be empty");
  s.get("state_file", src.state_file);
  if (s.node("state_file") && src.state_file.empty())
    fail(s.key("state_file"), "must not be empty");
  s.check_unknown();
  return src;
}

}  // namespace

namespace {

struct ResolvedCalibration {
  Calibration calibration;
  std::string quality;
};

/// `base` with the [calibration] keys of the file at `path` applied; a sensor key given both
/// inline (`inline_keys`) and in the file is an error.
ResolvedCalibration read_calibration_file(const std::string& path, const Calibration& base,
                                          bool inline_keys) {
  const std::string text = read_regular_file(path, "calibration file");
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(fmt::format("{}:{}:{}: {}", path, where.line, where.column, e.description()));
  }
  for (const auto& [k, v] : root)
    if (k.str() != "calibration")
      throw ConfigError(
          fmt::format("{}: {}: unknown table (a calibration file holds "
                      "[calibration] only)",
                      path, k.str()));
  const auto* table = root["calibration"].as_table();
  if (!table) throw ConfigError(fmt::format("{}: no [calibration] table", path));
  try {
    Section s(table, "calibration");
    ResolvedCalibration r{base, {}};
    const bool sensors = read_calibration(s, r.calibration, r.quality);
    s.check_unknown();
    if (sensors && inline_keys)
      throw ConfigError(
          "calibration: sensor keys are given both in [calibration] and in the calibration "
          "file; keep them in one place");
    return r;
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("{}: {}", path, e.what()));
  }
}

}  // namespace

void resolve_calibration_file(Config& c) {
  if (!c.calibration_file.empty()) {
    auto r = read_calibration_file(c.calibration_file, c.calibration, c.calibration_inline);
    c.calibration = r.calibration;
    c.calibration_quality = r.quality;
  }
  // Each IMU starts from the shared [calibration]; its own file and mounting replace those.
  for (auto& src : c.sources) {
    src.calibration = c.calibration;
    src.calibration_quality = c.calibration_quality;
    if (!src.calibration_file.empty()) {
      Calibration inline_only = c.calibration;
      auto r = read_calibration_file(src.calibration_file, inline_only, c.calibration_inline);
      src.calibration = r.calibration;
      src.calibration_quality = r.quality;
    }
    if (src.mounting) src.calibration.mounting = *src.mounting;
  }
}

std::string state_file_of(const Config& c, std::size_t i) {
  if (i < c.sources.size() && !c.sources[i].state_file.empty()) return c.sources[i].state_file;
  return c.sources.size() <= 1 ? c.state_file : std::string();
}

std::string calibration_file_of(const Config& c, std::size_t i) {
  if (i < c.sources.size() && !c.sources[i].calibration_file.empty())
    return c.sources[i].calibration_file;
  return c.calibration_file;
}

RedundancySettings parse_redundant_option(std::string_view text, std::string_view key) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0 || eq + 1 >= text.size())
    fail(key, fmt::format("'{}': expected NAME=SOURCE,SOURCE[,...]", text));
  RedundancySettings r;
  r.name = std::string(text.substr(0, eq));
  std::string_view rest = text.substr(eq + 1);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    r.members.emplace_back(rest.substr(0, comma));
    if (r.members.back().empty()) fail(key, fmt::format("'{}': an empty source name", text));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
  }
  return r;
}

std::optional<std::string> bad_source_name(std::string_view name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxSourceNameBytes)
    return fmt::format("is longer than {} bytes", kMaxSourceNameBytes);
  if (name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
      std::string_view::npos)
    return "has characters not allowed (letters, digits, '_' and '-' only)";
  return std::nullopt;
}

SourceSpec parse_source_option(const std::string& text, std::string_view key) {
  SourceSpec s;
  const auto eq = text.find('=');
  if (eq != std::string::npos && text.find_first_of(":?/", 0) > eq) {
    s.name = text.substr(0, eq);
    s.uri = text.substr(eq + 1);
    if (auto why = bad_source_name(s.name))
      fail(key,
           fmt::format("source name '{}' {} (expected NAME=URI, e.g. imu0=sim:)", s.name, *why));
    if (s.uri.empty()) fail(key, fmt::format("source '{}' has no URI", s.name));
    return s;
  }
  s.uri = text;
  return s;
}

void name_sources(std::vector<SourceSpec>& sources, std::string_view key) {
  if (sources.size() > kMaxSources)
    fail(key, fmt::format("{} sources, at most {}", sources.size(), kMaxSources));
  for (std::size_t i = 0; i < sources.size(); ++i)
    if (sources[i].name.empty()) sources[i].name = fmt::format("imu{}", i);
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (auto why = bad_source_name(sources[i].name))
      fail(key, fmt::format("source name '{}' {}", sources[i].name, *why));
    for (std::size_t j = 0; j < i; ++j)
      if (sources[i].name == sources[j].name)
        fail(key, fmt::format("the source name '{}' is given twice (each source needs its own)",
                              sources[i].name));
  }
}

std::string_view to_string(BiasPolicy p) noexcept {
  return p == BiasPolicy::kRelearn ? "relearn" : "trust";
}

mode_t parse_octal_mode(const std::string& s, std::string_view key) {
  if (s.empty() || s.size() > 5 || s.find_first_not_of("01234567") != std::string::npos)
    fail(key, fmt::format("'{}' is not an octal file mode", s));
  const auto v = std::stoul(s, nullptr, 8);
  if (v > 07777) fail(key, fmt::format("'{}' is not an octal file mode", s));
  return static_cast<mode_t>(v);
}

BiasPolicy parse_bias_policy(const std::string& text, std::string_view key) {
  if (text == "trust") return BiasPolicy::kTrust;
  if (text == "relearn") return BiasPolicy::kRelearn;
  fail(key, fmt::format("'{}' is not trust or relearn", text));
}

EarthFrame parse_frame_option(const std::string& text, std::string_view key) {
  const auto f = parse_earth_frame(text);
  if (!f) fail(key, fmt::format("'{}' is not ENU, NED or NWU", text));
  return *f;
}

TriggerSpec parse_trigger_option(const std::string& text, std::string_view key) {
  const auto bad = [&](std::string_view why) {
    fail(key,
         fmt::format("'{}' {} (expected NAME=CHIP:LINE, e.g. camera=gpiochip0:17)", text, why));
  };
  const auto eq = text.find('=');
  const auto colon = text.rfind(':');
  if (eq == std::string::npos || colon == std::string::npos || colon < eq) bad("is malformed");
  TriggerSpec t;
  t.name = text.substr(0, eq);
  t.chip = text.substr(eq + 1, colon - eq - 1);
  const std::string line = text.substr(colon + 1);
  if (t.name.empty() || t.name.size() > 32 ||
      t.name.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
    bad("has a bad name (1 to 32 letters, digits, '_' or '-')");
  if (t.chip.empty()) bad("names no chip");
  if (line.empty() || line.size() > 4 || line.find_first_not_of("0123456789") != std::string::npos)
    bad("has a bad line offset (0 to 9999)");
  t.offset = static_cast<unsigned>(std::stoul(line));
  return t;
}

void check_triggers(const std::vector<TriggerSpec>& triggers, std::string_view key) {
  if (triggers.size() > kMaxTriggerLines)
    fail(key, fmt::format("{} lines, at most {}", triggers.size(), kMaxTriggerLines));
  for (std::size_t i = 0; i < triggers.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      if (triggers[i].name == triggers[j].name)
        fail(key, fmt::format("the name '{}' is given twice", triggers[i].name));
      if (triggers[i].chip == triggers[j].chip && triggers[i].offset == triggers[j].offset)
        fail(key, fmt::format("{}:{} is given twice", triggers[i].chip, triggers[i].offset));
    }
}

BodyFrame parse_body_option(const std::string& text, std::string_view key) {
  const auto b = parse_body_frame(text);
  if (!b) fail(key, fmt::format("'{}' is not FLU or FRD", text));
  return *b;
}

HostPort parse_host_port(const std::string& text, std::string_view key) {
  const auto colon = text.rfind(':');
  const bool port_only = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  if (colon == std::string::npos && !port_only)
    fail(key, fmt::format("'{}' is not HOST:PORT (e.g. 127.0.0.1:2947)", text));
  HostPort hp;
  // A port alone ("2947" or ":2947") binds loopback: serving other hosts must be asked for.
  hp.host = port_only ? std::string() : text.substr(0, colon);
  if (hp.host.empty()) hp.host = "127.0.0.1";
  in_addr addr{};
  if (::inet_pton(AF_INET, hp.host.c_str(), &addr) != 1)
    fail(key, fmt::format("'{}' is not an IPv4 address", hp.host));
  const std::string port = port_only ? text : text.substr(colon + 1);
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    fail(key, fmt::format("'{}' is not a port number", port));
  const unsigned long p = std::stoul(port);
  if (p == 0 || p > 65535) fail(key, fmt::format("port {} is out of range [1, 65535]", p));
  hp.port = static_cast<unsigned short>(p);
  return hp;
}

Config parse_config(std::string_view text, std::string_view origin) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(
        fmt::format("{}:{}:{}: {}", origin, where.line, where.column, e.description()));
  }
  static const std::set<std::string> known_tables{"source",      "socket",   "output", "filter",
                                                  "calibration", "control",  "state",  "daemon",
                                                  "trigger",     "redundant"};
  for (const auto& [k, v] : root) {
    const std::string name(k.str());
    if (!known_tables.count(name)) fail(name, "unknown table");
    if (name == "source" && v.is_array_of_tables()) continue;  // [[source]]
    if (!v.is_table()) fail(name, "expected a table ([" + name + "])");
  }
  auto section = [&](const char* name) { return Section(root[name].as_table(), name); };

  Config c;
  if (const auto* many = root["source"].as_array()) {
    for (std::size_t i = 0; i < many->size(); ++i) {
      Section s((*many)[i].as_table(), fmt::format("source[{}]", i));
      c.sources.push_back(read_source(s));
    }
    name_sources(c.sources, "source.name");
  } else if (root["source"].as_table()) {
    Section s = section("source");
    c.sources.push_back(read_source(s));
    name_sources(c.sources, "source.name");
  }
  {
    Section s = section("socket");
    s.get("path", c.socket_path);
    if (const auto* n = s.node("mode")) c.socket_mode = parse_mode(*n, s.key("mode"));
    s.get("group", c.socket_group);
    s.get("listen", c.listen);
    s.get_int("max_clients", c.max_clients, 1, kMaxClientCount);
    s.get_int("max_tcp_clients", c.max_tcp_clients, 0, kMaxClientCount);
    s.get_int("reserved_local_clients", c.reserved_local_clients, 0, kMaxClientCount);
    s.get_int("max_clients_per_peer", c.max_clients_per_peer, 0, kMaxClientCount);
    s.get("line_timeout_s", c.line_timeout_s, 0.0, kMaxLineTimeoutS);
    s.check_unknown();
  }
  {
    Section s = section("output");
    s.get_int("queue_bytes", c.queue.max_bytes, 0, std::int64_t{1} << 32);
    s.get_int("queue_records", c.queue.max_records, 0, 10'000'000);
    std::string frame;
    s.get("frame", frame);
    if (s.node("frame")) c.default_frame = parse_frame_option(frame, "output.frame");
    std::string body;
    s.get("body", body);
    if (s.node("body")) c.default_body = parse_body_option(body, "output.body");
    s.get("declination_deg", c.declination_deg, -180.0, 180.0);
    s.get("stale_after_s", c.stale_after_s, 0.001, 3600.0);
    s.check_unknown();
  }
  {
    Section s = section("trigger");
    if (const auto* n = s.node("lines")) {
      const auto* a = n->as_array();
      if (!a) fail(s.key("lines"), "expected an array of \"NAME=CHIP:LINE\" strings");
      for (const auto& e : *a) {
        if (!e.is_string()) fail(s.key("lines"), "expected an array of \"NAME=CHIP:LINE\" strings");
        c.triggers.push_back(parse_trigger_option(e.as_string()->get(), s.key("lines")));
      }
      check_triggers(c.triggers, s.key("lines"));
    }
    s.check_unknown();
  }
  {
    Section s = section("filter");
    for (const auto& p : fusion::param_specs()) {
      if (p.number) {
        s.get(p.key, c.filter.*p.number, p.min, p.max);
      } else {
        s.get(p.key, c.filter.*p.flag);
      }
    }
    s.check_unknown();
  }
  {
    Section s = section("calibration");
    c.calibration_inline = read_calibration(s, c.calibration, c.calibration_quality);
    s.get("file", c.calibration_file);
    if (s.node("file") && c.calibration_file.empty()) fail("calibration.file", "must not be empty");
    s.check_unknown();
  }
  {
    Section s = section("control");
    s.get("enabled", c.control.enabled);
    s.get_ids("allow_uids", c.control.uids);
    s.get_ids("allow_gids", c.control.gids);
    s.check_unknown();
  }
  {
    Section s = section("state");
    s.get("file", c.state_file);
    std::string policy;
    s.get("bias_policy", policy);
    if (s.node("bias_policy")) c.bias_policy = parse_bias_policy(policy, "state.bias_policy");
    s.check_unknown();
  }
  if (root["redundant"].as_table()) {
    Section s = section("redundant");
    RedundancySettings r;
    s.get("name", r.name);
    s.get("sources", r.members);
    s.get("rate_bound_deg_s", r.rate_bound_deg_s, 0.01, 1000.0);
    s.get("rate_scale_tolerance", r.rate_scale_tolerance, 0.0, 1.0);
    s.get("tilt_bound_deg", r.tilt_bound_deg, 0.01, 180.0);
    s.get("persist_s", r.persist_s, 0.0, 60.0);
    s.get("dropout_s", r.dropout_s, 0.001, 60.0);
    s.get("readmit_s", r.readmit_s, 0.0, 3600.0);
    s.get("blend_tau_s", r.blend_tau_s, 0.0, 600.0);
    s.check_unknown();
    if (r.name.empty()) fail(s.key("name"), "the redundant output needs a name");
    c.redundant = std::move(r);
  }
  {
    Section s = section("daemon");
    s.get("allow_root", c.allow_root);
    s.get_int("wait_clients", c.wait_clients, 0, 100000);
    s.get("drain_timeout_s", c.drain_timeout_s, 0.0, 3600.0);
    s.get_int("coalesce_us", c.coalesce_us, 0, kMaxCoalesceUs);
    s.get("log_level", c.log_level);
    s.get("log_target", c.log_target);
    s.check_unknown();
  }
  return c;
}

Config load_config_file(const std::string& path) {
  return parse_config(read_regular_file(path, "config file"), path);
}

void validate(const Config& c) {
  if (c.sources.empty()) fail("source.uri", "no source given (use --source URI or [source] uri)");
  for (const auto& src : c.sources)
    if (src.uri.empty()) fail("source.uri", fmt::format("source '{}' has no uri", src.name));
  if (c.sources.size() > 1 && !c.state_file.empty())
    fail("state.file",
         fmt::format("one gyro bias file cannot serve {} sources; give each [[source]] its own "
                     "state_file",
                     c.sources.size()));
  for (std::size_t i = 0; i < c.sources.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (!c.sources[i].state_file.empty() && c.sources[i].state_file == c.sources[j].state_file)
        fail("source.state_file",
             fmt::format("sources '{}' and '{}' both keep their gyro bias in '{}'",
                         c.sources[j].name, c.sources[i].name, c.sources[i].state_file));
  if (c.redundant) {
    const auto& r = *c.redundant;
    if (auto why = bad_source_name(r.name))
      fail("redundant.name", fmt::format("'{}' {}", r.name, *why));
    if (r.members.size() < 2)
      fail("redundant.sources",
           fmt::format("{} source(s): a redundant output needs at least two", r.members.size()));
    for (const auto& src : c.sources)
      if (src.name == r.name)
        fail("redundant.name",
             fmt::format("'{}' is already a source's name (the output needs its own)", r.name));
    for (std::size_t i = 0; i < r.members.size(); ++i) {
      const auto& m = r.members[i];
      if (std::none_of(c.sources.begin(), c.sources.end(),
                       [&](const SourceSpec& src) { return src.name == m; }))
        fail("redundant.sources", fmt::format("'{}' is not a source", m));
      for (std::size_t j = 0; j < i; ++j)
        if (r.members[j] == m) fail("redundant.sources", fmt::format("'{}' is given twice", m));
    }
  }
  if (c.socket_path.empty()) fail("socket.path", "must not be empty");
  if (c.socket_path.size() >= 108)
    fail("socket.path",
         fmt::format("'{}' is longer than a Unix socket path may be", c.socket_path));
  if (!c.listen.empty()) parse_host_port(c.listen, "socket.listen");
  if (!c.listen.empty() && c.reserved_local_clients >= c.max_clients)
    fail("socket.reserved_local_clients",
         fmt::format("{} leaves no slot for TCP clients (socket.max_clients = {})",
                     c.reserved_local_clients, c.max_clients));
  if (c.queue.max_bytes == 0 && c.queue.max_records == 0)
    fail("output.queue_bytes", "output.queue_bytes and output.queue_records may not both be 0");
  static const std::set<std::string> levels{"trace", "debug", "info", "warn", "error", "off"};
  if (!levels.count(c.log_level))
    fail("daemon.log_level",
         fmt::format("'{}' is not trace, debug, info, warn, error or off", c.log_level));
  if (c.log_target != "auto" && c.log_target != "stderr" && c.log_target != "journal")
    fail("daemon.log_target", fmt::format("'{}' is not auto, stderr or journal", c.log_target));
}

}  // namespace quatd::daemon
