// SPDX-License-Identifier: MIT
// Example: print the orientation of a running quatd as yaw, pitch and roll in degrees, using
// only the installed quatd::client library.
//
//   watch [SOCKET] [COUNT]     defaults: /run/quatd/quatd.sock, until the stream ends
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <numbers>
#include <string>

#include <quatd/client/connection.hpp>
#include <quatd/client/record.hpp>

int main(int argc, char** argv) {
  const std::string socket = argc > 1 ? argv[1] : "/run/quatd/quatd.sock";
  const long count = argc > 2 ? std::strtol(argv[2], nullptr, 10) : -1;
  try {
    auto conn = quatd::client::Connection::connect_unix(socket);
    conn.expect_greeting(5000);
    quatd::client::WatchOptions options;
    options.format = quatd::client::FrameFormat::kEuler;
    options.binary = true;  // fixed-size frames: no JSON parsing per record
    conn.watch(options, 5000);
    std::printf("%8s %10s %8s %8s %8s  flags\n", "seq", "t_s", "yaw", "pitch", "roll");
    constexpr double kDeg = 180.0 / std::numbers::pi;
    for (long n = 0; count < 0 || n < count; ++n) {
      const auto r = conn.next_record(10000);
      if (!r) {
        std::fprintf(stderr, "no record from quatd for 10 s\n");
        return 1;
      }
      std::string flags;
      for (const auto name : quatd::client::flag_names(r->flags))
        flags += (flags.empty() ? "" : ",") + std::string(name);
      std::printf("%8llu %10.3f %8.2f %8.2f %8.2f  %s\n", static_cast<unsigned long long>(r->seq),
                  r->t_s, r->values[0] * kDeg, r->values[1] * kDeg, r->values[2] * kDeg,
                  flags.empty() ? "-" : flags.c_str());
      std::fflush(stdout);
    }
  } catch (const quatd::client::StreamEnded& e) {
    // quatd ended the stream in order (its replay ended, it was stopped): the normal end
    // without COUNT.
    if (count < 0) return 0;
    std::fprintf(stderr, "watch: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "watch: %s\n", e.what());
    return 1;
  }
  return 0;
}
