// SPDX-License-Identifier: MIT
// The connection errors carry a hint because the usual causes (daemon not running, wrong
// socket, user not in the quatd group) are all fixed outside quatctl.
#include "daemon_client.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

#include "commands.hpp"
#include "quatd/daemon/frames.hpp"

namespace quatd::quatctl {
namespace {

std::string hint(int err, bool tcp) {
  switch (err) {
    case ENOENT:
    case ECONNREFUSED:
      return tcp ? " — is quatd running and listening there (socket.listen)? (--tcp HOST:PORT)"
                 : " — is quatd running? (--socket PATH)";
    case EACCES:
    case EPERM:
      return " — is your user in the quatd group? (sudo usermod -aG quatd $USER, then log in "
             "again)";
    default:
      return {};
  }
}

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string fixed(double v, int width, int precision) {
  if (std::isnan(v)) return fmt::format("{:>{}}", "-", width);
  return fmt::format("{:>{}.{}f}", v, width, precision);
}

}  // namespace

void add_address_options(CLI::App& cmd, DaemonAddress& a) {
  auto* s =
      cmd.add_option("--socket", a.socket, "quatd's Unix socket")->default_str(kDefaultSocket);
  auto* t = cmd.add_option("--tcp", a.tcp,
                           "connect over TCP to HOST:PORT (IPv4) instead of the Unix socket");
  s->excludes(t);
  cmd.add_option("--source", a.source,
                 "which of the daemon's sources (IMUs) to read, by name (default: its first)");
}

std::string watch_text(nlohmann::json watch, const DaemonAddress& a) {
  if (!a.source.empty()) watch["source"] = a.source;
  return watch.dump();
}

client::Connection connect_to_daemon(const DaemonAddress& a, std::string* greeting) {
  const bool tcp = !a.tcp.empty();
  const std::string where = tcp ? a.tcp : a.socket;
  try {
    auto conn =
        tcp ? client::Connection::connect_tcp(a.tcp) : client::Connection::connect_unix(a.socket);
    std::string g = conn.expect_greeting(kAnswerTimeoutMs);
    if (greeting) *greeting = std::move(g);
    return conn;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  } catch (const std::system_error& e) {
    throw std::runtime_error(fmt::format("cannot connect to {}: {}{}", where, e.code().message(),
                                         hint(e.code().value(), tcp)));
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("{}: {}", where, e.what()));
  }
}

client::FrameFormat format_option(const std::string& name) {
  if (const auto f = client::parse_format(name)) return *f;
  throw UsageError(fmt::format(
      "--format: unknown format '{}' (expected quaternion, matrix, euler or raw)", name));
}

std::string frame_option(const std::string& name) {
  const auto f = daemon::parse_earth_frame(name);
  if (!f)
    throw UsageError(fmt::format("--frame: unknown frame '{}' (expected ENU, NED or NWU)", name));
  return std::string(daemon::to_string(*f));
}

std::string body_option(const std::string& name) {
  const auto b = daemon::parse_body_frame(name);
  if (!b)
    throw UsageError(
        fmt::format("--body: unknown body convention '{}' (expected FLU or FRD)", name));
  return std::string(daemon::to_string(*b));
}

std::uint32_t extras_option(const std::string& names) {
  std::uint32_t mask = 0;
  std::size_t start = 0;
  while (start <= names.size()) {
    const auto comma = std::min(names.find(',', start), names.size());
    const std::string name = names.substr(start, comma - start);
    const auto e = client::parse_extra(name);
    if (!e) {
      std::string known;
      for (const auto& x : client::kExtras)
        known += (known.empty() ? "" : ", ") + std::string(x.name);
      throw UsageError(fmt::format("--extras: unknown extra '{}' (expected {})", name, known));
    }
    mask |= client::extra_bit(*e);
    start = comma + 1;
  }
  return mask;
}

std::string record_header(client::FrameFormat format, const PrintOptions& o) {
  std::string h = fmt::format("{:>8} {:>12}", "seq", "t_s");
  switch (format) {
    case client::FrameFormat::kQuaternion:
      h += fmt::format(" {:>9} {:>9} {:>9} {:>9}", "w", "x", "y", "z");
      break;
    case client::FrameFormat::kMatrix:
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          h += fmt::format(" {:>8}", fmt::format("r{}{}", r, c));
      break;
    case client::FrameFormat::kEuler: {
      const char* u = o.degrees ? "deg" : "rad";
      h += fmt::format(" {:>10} {:>10} {:>10}", fmt::format("yaw_{}", u),
                       fmt::format("pitch_{}", u), fmt::format("roll_{}", u));
      break;
    }
    case client::FrameFormat::kRaw: {
      const char* gu = o.degrees ? "dps" : "rps";
      for (const char* a : {"x", "y", "z"})
        h += fmt::format(" {:>9}", fmt::format("g{}_{}", a, gu));
      for (const char* a : {"x", "y", "z"})
        h += fmt::format(" {:>9}", fmt::format("a{}_ms2", a));
      for (const char* a : {"x", "y", "z"})
        h += fmt::format(" {:>9}", fmt::format("m{}_uT", a));
      break;
    }
  }
  for (std::size_t i = 0; i < client::kExtras.size(); ++i) {
    if (!((o.extras >> i) & 1u)) continue;
    switch (static_cast<client::Extra>(i)) {
      case client::Extra::kRate:
        for (const char* a : {"x", "y", "z"})
          h += fmt::format(" {:>9}", fmt::format("w{}_{}", a, o.degrees ? "dps" : "rps"));
        break;
      case client::Extra::kLinAcc:
        for (const char* a : {"x", "y", "z"})
          h += fmt::format(" {:>9}", fmt::format("l{}_ms2", a));
        break;
      case client::Extra::kLinAccEarth:
        for (const char* a : {"x", "y", "z"})
          h += fmt::format(" {:>9}", fmt::format("le{}_ms2", a));
        break;
      case client::Extra::kUtc:
        h += fmt::format(" {:>17}", "utc_s");
        break;
      case client::Extra::kLatency:
        h += fmt::format(" {:>10}", "latency_us");
        break;
      case client::Extra::kCov:
        // The standard deviations on the diagonal; the record's 9 values are in --json.
        h += fmt::format(" {:>11} {:>11}", "tilt_sd_deg", "head_sd_deg");
        break;
    }
  }
  return h + "  flags";
}

std::string record_line(const client::Record& r, const PrintOptions& o) {
  std::string s = fmt::format("{:>8} {}", r.seq, fixed(r.t_s, 12, 4));
  switch (r.format) {
    case client::FrameFormat::kQuaternion:
      for (std::size_t i = 0; i < 4; ++i)
        s += " " + fixed(r.values[i], 9, 5);
      break;
    case client::FrameFormat::kMatrix:
      for (std::size_t i = 0; i < 9; ++i)
        s += " " + fixed(r.values[i], 8, 4);
      break;
    case client::FrameFormat::kEuler:
      for (std::size_t i = 0; i < 3; ++i)
        s += " " + (o.degrees ? fixed(r.values[i] * kRadToDeg, 10, 2) : fixed(r.values[i], 10, 4));
      break;
    case client::FrameFormat::kRaw:
      for (std::size_t i = 0; i < 3; ++i)
        s += " " + fixed(o.degrees ? r.values[i] * kRadToDeg : r.values[i], 9, 4);
      for (std::size_t i = 3; i < 9; ++i)
        s += " " + fixed(r.values[i], 9, 3);
      break;
  }
  for (std::size_t i = 0; i < client::kExtras.size(); ++i) {
    const auto e = static_cast<client::Extra>(i);
    if (!((o.extras >> i) & 1u)) continue;
    const auto v = r.extra(e);
    const double nan = std::nan("");
    const auto at = [&v, nan](std::size_t k) { return k < v.size() ? v[k] : nan; };
    switch (e) {
      case client::Extra::kRate:
        for (std::size_t k = 0; k < 3; ++k)
          s += " " + fixed(o.degrees ? at(k) * kRadToDeg : at(k), 9, 4);
        break;
      case client::Extra::kLinAcc:
      case client::Extra::kLinAccEarth:
        for (std::size_t k = 0; k < 3; ++k)
          s += " " + fixed(at(k), 9, 3);
        break;
      case client::Extra::kUtc:
        s += " " + fixed(at(0), 17, 6);
        break;
      case client::Extra::kLatency:
        s += " " + fixed(at(0) * 1e6, 10, 1);
        break;
      case client::Extra::kCov:
        s += " " + fixed(std::sqrt(at(0)) * kRadToDeg, 11, 3);
        s += " " + fixed(std::sqrt(at(8)) * kRadToDeg, 11, 3);
        break;
    }
  }
  const auto names = client::flag_names(r.flags);
  return s + "  " + (names.empty() ? std::string("-") : fmt::format("{}", fmt::join(names, ",")));
}

}  // namespace quatd::quatctl
