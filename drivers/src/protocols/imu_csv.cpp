// SPDX-License-Identifier: MIT
// IMU CSV line parser and encoder. Lines are collected up to '\n' (a '\r' before it is
// dropped) so a corrupt line costs exactly that line; an overlong line is discarded up to the
// next '\n' so that a stream of garbage without newlines cannot grow the buffer.
#include "quatd/drivers/protocols/imu_csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <string>

#include <fmt/format.h>

namespace quatd::drivers::protocols::imu_csv {
namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool parse_double(std::string_view s, double& v) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v);
}

class CsvParser final : public Parser {
 public:
  void feed(std::span<const std::uint8_t> bytes, std::vector<DeviceSample>& out) override {
    for (const std::uint8_t b : bytes) {
      const char c = static_cast<char>(b);
      if (c == '\n') {
        if (!overlong_) handle_line(out);
        overlong_ = false;
        line_.clear();
        continue;
      }
      if (overlong_) continue;
      if (line_.size() + 1 >= kMaxLine) {
        ++length_errors_;
        overlong_ = true;
        line_.clear();
        continue;
      }
      line_.push_back(c);
    }
  }

  void reset() override {
    line_.clear();
    // After a reconnect the first bytes may be the tail of a line: skip to the next '\n'.
    overlong_ = true;
  }

  [[nodiscard]] std::vector<Counter> counters() const override {
    return {{"syntax_errors", syntax_errors_},
            {"bad_checksum", bad_checksum_},
            {"length_errors", length_errors_},
            {"comments", comments_}};
  }
  [[nodiscard]] std::uint64_t bad_frames() const override {
    return syntax_errors_ + bad_checksum_ + length_errors_;
  }
  [[nodiscard]] std::optional<double> announced_rate_hz() const override { return rate_hz_; }

 private:
  void handle_line(std::vector<DeviceSample>& out) {
    std::string_view l(line_);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    if (l.empty()) return;
    if (l.front() == '#') {
      ++comments_;
      const auto k = l.find("rate_hz=");
      if (k != std::string_view::npos) {
        std::string_view v = l.substr(k + 8);
        v = v.substr(0, v.find_first_of(" \t"));
        double r = 0.0;
        if (parse_double(v, r) && r > 0.0) rate_hz_ = r;
      }
      return;
    }
    const auto star = l.rfind('*');
    if (star != std::string_view::npos) {
      const std::string_view hh = l.substr(star + 1);
      const int hi = hh.size() == 2 ? hex_digit(hh[0]) : -1;
      const int lo = hh.size() == 2 ? hex_digit(hh[1]) : -1;
      if (hi < 0 || lo < 0) {
        ++syntax_errors_;
        return;
      }
      l = l.substr(0, star);
      if (checksum(l) != hi * 16 + lo) {
        ++bad_checksum_;
        return;
      }
    }
    std::array<std::string_view, 12> f{};
    std::size_t n = 0;
    while (true) {
      const auto comma = l.find(',');
      if (n == f.size()) {
        ++syntax_errors_;
        return;
      }
      f[n++] = l.substr(0, comma);
      if (comma == std::string_view::npos) break;
      l.remove_prefix(comma + 1);
    }
    if (n != 7 && n != 8 && n != 10 && n != 11) {
      ++syntax_errors_;
      return;
    }
    std::uint64_t t_us = 0;
    const auto [ptr, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), t_us);
    if (ec != std::errc() || ptr != f[0].data() + f[0].size() || f[0].empty() ||
        t_us > (std::uint64_t{1} << 62) / 1000) {
      ++syntax_errors_;
      return;
    }
    std::array<double, 10> v{};
    for (std::size_t i = 1; i < n; ++i) {
      if (!parse_double(f[i], v[i - 1])) {
        ++syntax_errors_;
        return;
      }
    }
    DeviceSample s;
    s.t_dev_ns = static_cast<std::int64_t>(t_us) * 1000;
    s.accel = {v[0], v[1], v[2]};
    s.gyro = {v[3], v[4], v[5]};
    if (n >= 10) s.mag = fusion::Vec3{v[6], v[7], v[8]};
    if (n == 8) s.temp_c = v[6];
    if (n == 11) s.temp_c = v[9];
    out.push_back(s);
  }

  std::string line_;
  bool overlong_ = false;
  std::optional<double> rate_hz_;
  std::uint64_t syntax_errors_ = 0, bad_checksum_ = 0, length_errors_ = 0, comments_ = 0;
};

class CsvEncoder final : public Encoder {
 public:
  explicit CsvEncoder(const ProtocolOptions& o) : rate_hz_(o.nominal_rate_hz) {}

  [[nodiscard]] std::vector<std::uint8_t> describe() override {
    std::string l = "# imu-csv v1 fields=t_us,ax,ay,az,gx,gy,gz[,mx,my,mz][,temp]";
    l += " units=us,m/s2,rad/s,uT,degC";
    if (rate_hz_ > 0.0) l += fmt::format(" rate_hz={}", rate_hz_);
    l += '\n';
    return {l.begin(), l.end()};
  }

  void encode(const DeviceSample& s, std::vector<std::uint8_t>& out) override {
    const std::int64_t t_ns = s.t_dev_ns.value_or(0);
    std::string l = fmt::format("{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}",
                                t_ns > 0 ? (t_ns + 500) / 1000 : 0, s.accel.x, s.accel.y, s.accel.z,
                                s.gyro.x, s.gyro.y, s.gyro.z);
    if (s.mag) l += fmt::format(",{:.9g},{:.9g},{:.9g}", s.mag->x, s.mag->y, s.mag->z);
    if (s.temp_c) l += fmt::format(",{:.9g}", *s.temp_c);
    l += fmt::format("*{:02X}\n", checksum(l));
    out.insert(out.end(), l.begin(), l.end());
  }

 private:
  double rate_hz_;
};

}  // namespace

std::uint8_t checksum(std::string_view text) noexcept {
  std::uint8_t x = 0;
  for (const char c : text)
    x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(c));
  return x;
}

std::unique_ptr<Parser> make_parser(const ProtocolOptions&) {
  return std::make_unique<CsvParser>();
}
std::unique_ptr<Encoder> make_encoder(const ProtocolOptions& options) {
  return std::make_unique<CsvEncoder>(options);
}

}  // namespace quatd::drivers::protocols::imu_csv
