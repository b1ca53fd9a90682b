// SPDX-License-Identifier: MIT
#include "quatd/recording/imu_columns.hpp"

#include <fmt/format.h>

namespace quatd::recording {
namespace {

template <std::size_t N>
std::optional<std::array<std::size_t, N>> find_group(const Header& h,
                                                     const std::array<const char*, N>& names,
                                                     const std::string& file, bool required) {
  std::array<std::size_t, N> idx{};
  std::size_t found = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (auto k = h.index(names[i])) {
      idx[i] = *k;
      ++found;
    }
  }
  if (found == N) return idx;
  if (found == 0 && !required) return std::nullopt;
  std::string all;
  for (const char* n : names)
    all += fmt::format("{}{}", all.empty() ? "" : ",", n);
  throw FormatError(file, 0, 0, fmt::format("header must have all of {} or none", all));
}

}  // namespace

ImuColumns::ImuColumns(const Header& header, const std::string& file) : file_(file) {
  const auto t = header.index("t");
  if (!t) throw FormatError(file, 0, 0, "header has no 't' column");
  t_ = *t;
  gyro_ = *find_group<3>(header, {"gx", "gy", "gz"}, file, true);
  accel_ = *find_group<3>(header, {"ax", "ay", "az"}, file, true);
  mag_ = find_group<3>(header, {"mx", "my", "mz"}, file, false);
  truth_ = find_group<4>(header, {"qw", "qx", "qy", "qz"}, file, false);
  temp_ = header.index("temp");
  movement_ = header.index("movement");
  speed_ = header.index("speed");
}

ImuRecord ImuColumns::record(const Row& row) const {
  auto vec = [&](const std::array<std::size_t, 3>& c, const char* what,
                 bool required) -> std::optional<fusion::Vec3> {
    const int n = row.has(c[0]) + row.has(c[1]) + row.has(c[2]);
    if (n == 3) return fusion::Vec3{row.value(c[0]), row.value(c[1]), row.value(c[2])};
    if (n == 0 && !required) return std::nullopt;
    for (const auto k : c) {
      if (!row.has(k)) {
        throw FormatError(file_, row.line(), k + 1,
                          fmt::format("empty {} cell{}", what,
                                      required ? "" : " while others of the group are filled"));
      }
    }
    return std::nullopt;  // unreachable: n < 3 means some cell is empty
  };
  ImuRecord r;
  r.t_s = row.value(t_);
  r.gyro = *vec(gyro_, "gyro", true);
  r.accel = *vec(accel_, "accelerometer", true);
  if (mag_) r.mag = vec(*mag_, "magnetometer", false);
  if (truth_) {
    const auto& c = *truth_;
    const int n = row.has(c[0]) + row.has(c[1]) + row.has(c[2]) + row.has(c[3]);
    if (n == 4) {
      r.truth =
          fusion::Quaternion{row.value(c[0]), row.value(c[1]), row.value(c[2]), row.value(c[3])};
    } else if (n != 0) {
      throw FormatError(file_, row.line(), 0, "truth quaternion qw,qx,qy,qz is partly empty");
    }
  }
  if (temp_ && row.has(*temp_)) r.temp_c = row.value(*temp_);
  if (movement_ && row.has(*movement_)) r.movement = row.value(*movement_) != 0.0;
  if (speed_ && row.has(*speed_)) r.speed_m_s = row.value(*speed_);
  return r;
}

}  // namespace quatd::recording
