// SPDX-License-Identifier: MIT
// Example: read a quatd log, run the filter, print roll/pitch/yaw once a second of data.
#include <cstdio>
#include <exception>
#include <numbers>

#include "quatd/fusion/filter.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuse_log LOG.csv\n");
    return 2;
  }
  try {
    quatd::recording::Reader reader(argv[1]);
    const quatd::recording::ImuColumns columns(reader.header(), reader.path());
    quatd::fusion::Filter filter;
    double next_print = -1e300;
    std::size_t n = 0;
    while (const auto* row = reader.next()) {
      const auto r = columns.record(*row);
      filter.update({quatd::recording::seconds_to_ns(r.t_s), r.gyro, r.accel, r.mag});
      ++n;
      if (r.t_s >= next_print) {
        const auto e = quatd::fusion::to_euler(filter.orientation());
        const double deg = 180.0 / std::numbers::pi;
        std::printf("t=%9.3f  roll %7.2f  pitch %7.2f  yaw %7.2f deg\n", r.t_s, e.roll * deg,
                    e.pitch * deg, e.yaw * deg);
        next_print = r.t_s + 1.0;
      }
    }
    std::printf("%zu samples\n", n);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuse_log: %s\n", e.what());
    return 1;
  }
  return 0;
}
