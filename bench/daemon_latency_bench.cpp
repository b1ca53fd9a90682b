// SPDX-License-Identifier: MIT
// daemon_latency_bench: end-to-end latency of the real quatd, from a sample's time stamp (the
// host CLOCK_MONOTONIC time the sim source releases it, i.e. when it enters the pipeline) to a
// client receiving its binary record, with 1, 10 and 100 clients at 1 kHz and 8 kHz input;
// next to a bare Unix-socket round trip measured in the same run; the daemon's CPU time per
// 1000 samples/s and its resident memory. Prints a table; not a test (no assertions).
//
//   daemon_latency_bench [--seconds S] (default 3 per configuration)
#include <signal.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/connection.hpp"

namespace {

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// utime + stime of a process, seconds.
double cpu_seconds(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream f(s.substr(s.rfind(')') + 2));
  std::string field;
  double ut = 0, st = 0;
  for (int i = 3; i <= 15 && (f >> field); ++i) {
    if (i == 14) ut = std::stod(field);
    if (i == 15) st = std::stod(field);
  }
  return (ut + st) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

long rss_kib(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/status", pid));
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

struct Result {
  double p50_us, p99_us, cpu_pct_per_khz;
  long rss_kib;
  std::size_t frames;
};

Result run(const std::string& quatd, double rate_hz, int clients, double seconds) {
  const std::string sock = fmt::format("/tmp/quatd-bench-{}.sock", ::getpid());
  const std::string uri = fmt::format("sim:?motion=sine&rate={}&noise=none", rate_hz);
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<std::string> args = {quatd,    "--source",      uri,    "--socket",
                                     sock,     "--log-level",   "warn", "--queue-records",
                                     "100000", "--max-clients", "1000"};
    if (::geteuid() == 0) args.push_back("--allow-root");
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  std::vector<quatd::client::Connection> conns;
  for (int i = 0; i < clients; ++i) {
    for (int tries = 0;; ++tries) {
      try {
        conns.push_back(quatd::client::Connection::connect_unix(sock));
        break;
      } catch (const std::exception&) {
        if (tries > 500) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    conns.back().expect_greeting(5000);
    conns.back().request(R"({"cmd":"watch","encoding":"binary"})", "WATCH", 5000);
  }
  // Warm up, then measure CPU and latency over the same window.
  const int ep = ::epoll_create1(0);
  for (std::size_t i = 0; i < conns.size(); ++i) {
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = i;
    ::epoll_ctl(ep, EPOLL_CTL_ADD, conns[i].fd(), &ev);
  }
  std::vector<double> lat_us;
  lat_us.reserve(static_cast<std::size_t>(rate_hz * seconds * clients) + 1000);
  const std::int64_t warm_until = now_ns() + 500'000'000;
  std::int64_t start = 0, end = 0;
  double cpu0 = 0;
  std::vector<std::string> bufs(conns.size());
  for (;;) {
    const std::int64_t t = now_ns();
    if (start == 0 && t >= warm_until) {
      start = t;
      end = t + static_cast<std::int64_t>(seconds * 1e9);
      cpu0 = cpu_seconds(pid);
    }
    if (start != 0 && t >= end) break;
    epoll_event evs[128];
    const int n = ::epoll_wait(ep, evs, 128, 100);
    for (int k = 0; k < n; ++k) {
      const std::size_t i = evs[k].data.u64;
      char chunk[65536];
      const ssize_t got = ::recv(conns[i].fd(), chunk, sizeof(chunk), MSG_DONTWAIT);
      if (got <= 0) continue;
      const std::int64_t rx = now_ns();
      std::string& b = bufs[i];
      b.append(chunk, static_cast<std::size_t>(got));
      std::size_t pos = 0;
      constexpr std::size_t kSize = 56;
      while (b.size() - pos >= kSize) {
        const auto f = quatd::client::decode_frame(
            {reinterpret_cast<const std::uint8_t*>(b.data() + pos), kSize});
        pos += kSize;
        if (f && start != 0) lat_us.push_back(static_cast<double>(rx - f->t_ns) * 1e-3);
      }
      b.erase(0, pos);
    }
  }
  const double cpu = cpu_seconds(pid) - cpu0;
  const long rss = rss_kib(pid);
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
  ::close(ep);
  Result r{};
  r.frames = lat_us.size();
  r.p50_us = percentile(lat_us, 0.50);
  r.p99_us = percentile(lat_us, 0.99);
  r.cpu_pct_per_khz = 100.0 * cpu / seconds / (rate_hz / 1000.0);
  r.rss_kib = rss;
  return r;
}

/// Round trip of one byte over a Unix stream socketpair between two threads.
std::pair<double, double> bare_round_trip_us(int count) {
  int sv[2];
  ::socketpair(AF_UNIX, SOCK_STREAM, 0, sv);
  std::thread echo([&] {
    char c;
    for (int i = 0; i < count; ++i) {
      if (::read(sv[1], &c, 1) != 1) return;
      if (::write(sv[1], &c, 1) != 1) return;
    }
  });
  std::vector<double> rtt;
  char c = 'x';
  for (int i = 0; i < count; ++i) {
    const std::int64_t t0 = now_ns();
    if (::write(sv[0], &c, 1) != 1 || ::read(sv[0], &c, 1) != 1) break;
    rtt.push_back(static_cast<double>(now_ns() - t0) * 1e-3);
  }
  echo.join();
  ::close(sv[0]);
  ::close(sv[1]);
  return {percentile(rtt, 0.5), percentile(rtt, 0.99)};
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 3.0;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--seconds") seconds = std::stod(argv[i + 1]);
  ::signal(SIGPIPE, SIG_IGN);
  const auto [rt50, rt99] = bare_round_trip_us(20000);
  fmt::print("bare Unix-socket round trip (1 byte, two threads): p50 {:.1f} us, p99 {:.1f} us\n\n",
             rt50, rt99);
  fmt::print("{:>8} {:>8} {:>10} {:>10} {:>10} {:>16} {:>10}\n", "rate_hz", "clients", "records",
             "p50_us", "p99_us", "cpu_%_per_kHz", "rss_MiB");
  for (const double rate : {1000.0, 8000.0}) {
    for (const int clients : {1, 10, 100}) {
      const Result r = run(QUATD_PATH, rate, clients, seconds);
      fmt::print("{:>8.0f} {:>8} {:>10} {:>10.1f} {:>10.1f} {:>16.2f} {:>10.1f}\n", rate, clients,
                 r.frames, r.p50_us, r.p99_us, r.cpu_pct_per_khz,
                 static_cast<double>(r.rss_kib) / 1024.0);
    }
  }
  return 0;
}
