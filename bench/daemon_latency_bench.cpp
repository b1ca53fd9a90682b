// SPDX-License-Identifier: MIT
// daemon_latency_bench: end-to-end latency of the real quatd, from a sample's time stamp (the
// host CLOCK_MONOTONIC time the sim source releases it, i.e. when it enters the pipeline) to a
// client receiving its binary record, with 1, 10 and 100 clients at 1 kHz and 8 kHz input;
// next to a bare Unix-socket round trip measured in the same run, and to a bare fan-out (a
// timerfd loop that only writes ready-made frames to the same number of sockets, read by the
// same receiver): the floor that the kernel and the machine set for any publisher. Also the
// daemon's CPU time per 1000 samples/s and its resident memory. With `--flood N`, N more
// connections send `status` as fast as the daemon takes them while quatd is measured (the
// fan-out floor has no flood). With `--shm`, the same number of local clients watch through the
// shared-memory ring instead ("transport":"shm"), read by one receiving thread that blocks on
// the ring's futex and then reads every client's mapping (`--shm-threads`: one thread per
// client, each blocking on its own); these rows give quatd's CPU as % of one core, the records
// each reader saw and missed, and the ratio of their p99 to the fan-out floor's. Prints a
// table; not a test.
//
//   daemon_latency_bench [--seconds S] [--repeat N] [--rate HZ] [--clients N] [--flood N]
//                        [--shm] [--shm-threads] [--quatd PATH]
//   (default 3 s per configuration, 1 run, every rate and client count above, no flood, no
//   shm rows, the quatd of this build)
#include <poll.h>
#include <signal.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/timerfd.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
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
#include "quatd/client/shm_ring.hpp"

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
  std::uint64_t flood_answers = 0;  ///< status answers the flooders received, whole run
  // shm rows: records each reader saw (fewest, most) and missed (all readers together) over the
  // whole run, and whether every reader ended at the writer's count (each record written after
  // its watch was either seen or counted as missed).
  std::uint64_t seen_min = 0, seen_max = 0, missed = 0;
  bool accounted = true;
};

/// Connections whose binary frames carry the time their sample was due; receive() reads them
/// all from one thread (as a controller multiplexing its inputs would) and keeps, after a
/// warm-up, the delay from that time to the moment recv() returned each frame.
struct Window {
  std::vector<double> lat_us;
  std::int64_t start_ns = 0, end_ns = 0;

  /// For a receiving loop: reserves room for `streams` at `rate_hz` for `seconds`, the first
  /// time starts the 0.5 s warm-up, after it opens the window (calling `on_start`); false once
  /// the window is over.
  template <class OnStart>
  bool go_on(double seconds, double rate_hz, std::size_t streams, OnStart& on_start) {
    const std::int64_t t = now_ns();
    if (warm_until_ns == 0) {
      lat_us.reserve(static_cast<std::size_t>(rate_hz * seconds * static_cast<double>(streams)) +
                     1000);
      warm_until_ns = t + 500'000'000;
    }
    if (start_ns == 0 && t >= warm_until_ns) {
      start_ns = t;
      end_ns = t + static_cast<std::int64_t>(seconds * 1e9);
      on_start();
    }
    return start_ns == 0 || t < end_ns;
  }
  std::int64_t warm_until_ns = 0;
};

template <class OnStart>
Window receive(const std::vector<int>& fds, double seconds, double rate_hz, OnStart on_start) {
  const int ep = ::epoll_create1(0);
  for (std::size_t i = 0; i < fds.size(); ++i) {
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = i;
    ::epoll_ctl(ep, EPOLL_CTL_ADD, fds[i], &ev);
  }
  Window w;
  std::vector<std::string> bufs(fds.size());
  while (w.go_on(seconds, rate_hz, fds.size(), on_start)) {
    epoll_event evs[128];
    const int n = ::epoll_wait(ep, evs, 128, 100);
    for (int k = 0; k < n; ++k) {
      const std::size_t i = evs[k].data.u64;
      char chunk[65536];
      const ssize_t got = ::recv(fds[i], chunk, sizeof(chunk), MSG_DONTWAIT);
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
        if (f && w.start_ns != 0) w.lat_us.push_back(static_cast<double>(rx - f->t_ns) * 1e-3);
      }
      b.erase(0, pos);
    }
  }
  ::close(ep);
  return w;
}

/// The records of shared-memory readers: after the same warm-up as receive(), the delay from a
/// frame's time to the moment its reader copied it out of the ring. With `threads`, each reader
/// has a thread blocking in its own wait_next(); otherwise one thread blocks on the first
/// reader's ring (the readers share it) and then reads every reader's mapping.
template <class OnStart>
Window receive_shm(std::vector<quatd::client::ShmReader>& readers, double seconds, double rate_hz,
                   bool threads, std::vector<std::uint64_t>& seen, OnStart on_start) {
  Window w;
  seen.assign(readers.size(), 0);
  const auto keep = [](std::vector<double>& lat, std::uint64_t& n, const quatd::client::Frame& f,
                       bool started) {
    ++n;
    if (started) lat.push_back(static_cast<double>(now_ns() - f.t_ns) * 1e-3);
  };
  if (!threads) {
    while (w.go_on(seconds, rate_hz, readers.size(), on_start)) {
      readers.front().wait(100);
      for (std::size_t i = 0; i < readers.size(); ++i)
        while (const auto f = readers[i].next())
          keep(w.lat_us, seen[i], *f, w.start_ns != 0);
    }
  } else {
    std::atomic<bool> started{false}, stop{false};
    std::vector<std::vector<double>> lat(readers.size());
    std::vector<std::thread> pool;
    for (std::size_t i = 0; i < readers.size(); ++i) {
      pool.emplace_back([&, i] {
        while (!stop)
          if (const auto f = readers[i].wait_next(100)) keep(lat[i], seen[i], *f, started);
      });
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    w.start_ns = now_ns();
    started = true;
    on_start();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    w.end_ns = now_ns();
    started = false;
    stop = true;
    for (auto& t : pool)
      t.join();
    for (const auto& l : lat)
      w.lat_us.insert(w.lat_us.end(), l.begin(), l.end());
  }
  return w;
}

/// The CPU time of `pid` over the window that `run` (given the callback that marks its start)
/// receives in, then stops `pid` and sums up.
template <class Run>
Result measure_window(pid_t pid, double rate_hz, Run run) {
  double cpu0 = 0;
  Window w = run([&] { cpu0 = cpu_seconds(pid); });
  const double cpu_s = cpu_seconds(pid) - cpu0;
  const long rss = rss_kib(pid);
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
  const double window_s = static_cast<double>(w.end_ns - w.start_ns) * 1e-9;
  Result r{};
  r.frames = w.lat_us.size();
  r.p50_us = percentile(w.lat_us, 0.50);
  r.p99_us = percentile(w.lat_us, 0.99);
  r.cpu_pct_per_khz = 100.0 * cpu_s / window_s / (rate_hz / 1000.0);
  r.rss_kib = rss;
  return r;
}

/// Receives from `fds` (see receive()) while sampling the CPU time of `pid` over the same
/// window, then stops `pid` and sums up.
Result measure(pid_t pid, const std::vector<int>& fds, double seconds, double rate_hz) {
  return measure_window(pid, rate_hz,
                        [&](auto on_start) { return receive(fds, seconds, rate_hz, on_start); });
}

/// `count` connections that each send `status` lines whenever their socket takes them and
/// throw the answers away, from one thread, until destroyed.
class StatusFlood {
 public:
  StatusFlood(const std::string& sock, int count) {
    for (int i = 0; i < count; ++i) {
      auto c = quatd::client::Connection::connect_unix(sock);
      c.expect_greeting(5000);
      conns_.push_back(std::move(c));
    }
    if (count > 0) thread_ = std::thread([this] { run(); });
  }
  ~StatusFlood() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  StatusFlood(const StatusFlood&) = delete;
  StatusFlood& operator=(const StatusFlood&) = delete;
  [[nodiscard]] std::uint64_t answers() const noexcept { return answers_; }

 private:
  void run() {
    std::string burst;
    for (int i = 0; i < 64; ++i)
      burst += "{\"cmd\":\"status\"}\n";
    std::vector<pollfd> pfds;
    for (auto& c : conns_)
      pfds.push_back({c.fd(), POLLIN | POLLOUT, 0});
    char sink[65536];
    while (!stop_) {
      if (::poll(pfds.data(), pfds.size(), 50) <= 0) continue;
      for (auto& p : pfds) {
        if (p.revents & POLLIN) {
          const ssize_t n = ::recv(p.fd, sink, sizeof(sink), MSG_DONTWAIT);
          for (ssize_t k = 0; k < n; ++k)
            answers_ += sink[k] == '\n' ? 1 : 0;
        }
        if (p.revents & POLLOUT) [[maybe_unused]]
          const auto n = ::send(p.fd, burst.data(), burst.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      }
    }
  }
  std::vector<quatd::client::Connection> conns_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> answers_{0};
  std::thread thread_;
};

pid_t start_quatd(const std::string& quatd, const std::string& sock, double rate_hz) {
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
  return pid;
}

/// A greeted connection to the daemon that has just been started on `sock`.
quatd::client::Connection connect_when_up(const std::string& sock) {
  for (int tries = 0;; ++tries) {
    try {
      auto c = quatd::client::Connection::connect_unix(sock);
      c.expect_greeting(5000);
      return c;
    } catch (const std::exception&) {
      if (tries > 500) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

Result run_quatd(const std::string& quatd, double rate_hz, int clients, double seconds, int flood) {
  const std::string sock = fmt::format("/tmp/quatd-bench-{}.sock", ::getpid());
  const pid_t pid = start_quatd(quatd, sock, rate_hz);
  std::vector<quatd::client::Connection> conns;
  std::vector<int> fds;
  for (int i = 0; i < clients; ++i) {
    conns.push_back(connect_when_up(sock));
    conns.back().request(R"({"cmd":"watch","encoding":"binary"})", "WATCH", 5000);
    fds.push_back(conns.back().fd());
  }
  StatusFlood flooders(sock, flood);
  Result r = measure(pid, fds, seconds, rate_hz);
  r.flood_answers = flooders.answers();
  return r;
}

/// quatd with `clients` local clients watching binary quaternions through its shared-memory
/// ring, read as receive_shm() says.
Result run_quatd_shm(const std::string& quatd, double rate_hz, int clients, double seconds,
                     bool threads) {
  const std::string sock = fmt::format("/tmp/quatd-bench-{}.sock", ::getpid());
  const pid_t pid = start_quatd(quatd, sock, rate_hz);
  std::vector<quatd::client::Connection> conns;
  std::vector<quatd::client::ShmReader> readers;
  for (int i = 0; i < clients; ++i) {
    conns.push_back(connect_when_up(sock));
    readers.push_back(conns.back().watch_shm({}, 5000).reader);
  }
  std::vector<std::uint64_t> seen;
  Result r = measure_window(pid, rate_hz, [&](auto on_start) {
    return receive_shm(readers, seconds, rate_hz, threads, seen, on_start);
  });
  // The daemon is stopped: what is left in the rings is read, and then every reader must stand
  // at the writer's count.
  r.seen_min = UINT64_MAX;
  for (std::size_t i = 0; i < readers.size(); ++i) {
    while (readers[i].next())
      ++seen[i];
    r.seen_min = std::min(r.seen_min, seen[i]);
    r.seen_max = std::max(r.seen_max, seen[i]);
    r.missed += readers[i].missed();
    r.accounted = r.accounted && readers[i].position() == readers[i].written();
  }
  return r;
}

/// The floor any publisher on this machine stands on: a process that does nothing but wake on
/// an absolute timerfd at the input rate and write one ready-made 56-byte frame (stamped with
/// the tick's due time) to each of `clients` Unix stream sockets, one write per socket per
/// wake-up, read by the same receiver as quatd's records.
Result run_fanout(double rate_hz, int clients, double seconds) {
  std::vector<int> ours, theirs;
  for (int i = 0; i < clients; ++i) {
    int sv[2];
    ::socketpair(AF_UNIX, SOCK_STREAM, 0, sv);
    ours.push_back(sv[0]);
    theirs.push_back(sv[1]);
  }
  const auto period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const int fd : ours)
      ::close(fd);
    const int tfd = ::timerfd_create(CLOCK_MONOTONIC, 0);
    const std::int64_t t0 = now_ns() + 1'000'000;
    itimerspec its{};
    its.it_value = {static_cast<time_t>(t0 / 1'000'000'000), static_cast<long>(t0 % 1'000'000'000)};
    its.it_interval = {0, static_cast<long>(period_ns)};
    ::timerfd_settime(tfd, TFD_TIMER_ABSTIME, &its, nullptr);
    quatd::client::Frame f;
    f.count = 4;
    std::vector<std::uint8_t> frames;
    std::uint64_t tick = 0;
    for (;;) {
      std::uint64_t expirations = 0;
      if (::read(tfd, &expirations, sizeof(expirations)) != sizeof(expirations)) std::_Exit(1);
      frames.assign(56 * expirations, 0);
      for (std::uint64_t k = 0; k < expirations; ++k, ++tick) {
        f.seq = tick;
        f.t_ns = t0 + static_cast<std::int64_t>(tick) * period_ns;
        quatd::client::encode_frame(f, {frames.data() + 56 * k, 56});
      }
      for (const int fd : theirs)
        if (::send(fd, frames.data(), frames.size(), MSG_NOSIGNAL) < 0) std::_Exit(0);
    }
  }
  for (const int fd : theirs)
    ::close(fd);
  const Result r = measure(pid, ours, seconds, rate_hz);
  for (const int fd : ours)
    ::close(fd);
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

/// The run with the median p99 of `runs` (its p50, CPU and RSS come with it).
Result median_run(std::vector<Result> runs) {
  std::sort(runs.begin(), runs.end(),
            [](const Result& x, const Result& y) { return x.p99_us < y.p99_us; });
  return runs[runs.size() / 2];
}

int main(int argc, char** argv) {
  double seconds = 3.0;
  int repeat = 1;
  std::vector<double> rates = {1000.0, 8000.0};
  std::vector<int> client_counts = {1, 10, 100};
  int flood = 0;
  bool shm = false, shm_threads = false;
  std::string quatd = QUATD_PATH;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--shm") shm = true;
    if (a == "--shm-threads") shm = shm_threads = true;
    if (i + 1 == argc) break;
    if (a == "--seconds") seconds = std::stod(argv[i + 1]);
    if (a == "--repeat") repeat = std::max(1, std::stoi(argv[i + 1]));
    if (a == "--rate") rates = {std::stod(argv[i + 1])};
    if (a == "--clients") client_counts = {std::stoi(argv[i + 1])};
    if (a == "--flood") flood = std::max(0, std::stoi(argv[i + 1]));
    if (a == "--quatd") quatd = argv[i + 1];
  }
  ::signal(SIGPIPE, SIG_IGN);
  std::vector<std::pair<double, double>> rts;
  for (int k = 0; k < repeat; ++k)
    rts.push_back(bare_round_trip_us(20000));
  std::sort(rts.begin(), rts.end(), [](auto& x, auto& y) { return x.second < y.second; });
  const auto [rt50, rt99] = rts[rts.size() / 2];
  fmt::print("bare Unix-socket round trip (1 byte, two threads): p50 {:.1f} us, p99 {:.1f} us\n",
             rt50, rt99);
  fmt::print(
      "fanout: a bare timerfd + write loop to the same sockets, the floor for any publisher\n");
  if (flood > 0) fmt::print("quatd rows: {} more connections flood `status` meanwhile\n", flood);
  if (repeat > 1)
    fmt::print("each row: the run with the median p99 of {} runs (interleaved)\n", repeat);
  if (shm)
    fmt::print(
        "quatd-shm: the same clients through the shared-memory ring, read by {}; seen = records "
        "each reader got (fewest..most), missed = all readers' missed count, accounted = every "
        "reader ended at the writer's count; p99/fanout = the ratio to the floor's p99\n",
        shm_threads ? "one thread per reader" : "one thread");
  fmt::print("\n{:>8} {:>8} {:>9} {:>10} {:>10} {:>10} {:>14} {:>11} {:>8}", "rate_hz", "clients",
             "who", "records", "p50_us", "p99_us", "cpu_%_per_kHz", "cpu_%_core", "rss_MiB");
  if (flood > 0) fmt::print("{:>12}", "flood_answers");
  fmt::print("\n");
  for (const double rate : rates) {
    for (const int clients : client_counts) {
      std::vector<Result> floor_runs, quatd_runs, shm_runs;
      for (int k = 0; k < repeat; ++k) {
        floor_runs.push_back(run_fanout(rate, clients, seconds));
        quatd_runs.push_back(run_quatd(quatd, rate, clients, seconds, flood));
        if (shm) shm_runs.push_back(run_quatd_shm(quatd, rate, clients, seconds, shm_threads));
      }
      const Result floor = median_run(floor_runs);
      for (const int who : {0, 1, 2}) {
        if (who == 2 && !shm) continue;
        const Result r = who == 0 ? floor : median_run(who == 1 ? quatd_runs : shm_runs);
        fmt::print("{:>8.0f} {:>8} {:>9} {:>10} {:>10.1f} {:>10.1f} {:>14.2f} {:>11.1f} {:>8.1f}",
                   rate, clients,
                   who == 0   ? "fanout"
                   : who == 1 ? "quatd"
                              : "quatd-shm",
                   r.frames, r.p50_us, r.p99_us, r.cpu_pct_per_khz,
                   r.cpu_pct_per_khz * rate / 1000.0, static_cast<double>(r.rss_kib) / 1024.0);
        if (flood > 0 && who == 1) fmt::print("{:>12}", r.flood_answers);
        if (who == 2)
          fmt::print("   seen {}..{} missed {} accounted {} p99/fanout {:.2f}", r.seen_min,
                     r.seen_max, r.missed, r.accounted ? "yes" : "NO",
                     floor.p99_us > 0 ? r.p99_us / floor.p99_us : 0.0);
        fmt::print("\n");
      }
    }
  }
  return 0;
}
