// SPDX-License-Identifier: MIT
// serial_fanout_bench: quatd fed by an emulated IMUF serial device on a pty, fanning its
// records out to N Unix-socket clients, next to a bare relay that reads the same pty and writes
// the bytes to N sockets (the floor of any socket design: one read per wake-up, one write per
// client). Prints, per configuration, the CPU time each spends per input sample, their ratio,
// every client's seq gaps (quatd) and, with --syscalls, the system calls per sample by kind
// (perf trace -s over a second window, so that its overhead is not in the CPU figures).
// Prints figures, not verdicts (bench/serial-fanout.sh).
//
//   serial_fanout_bench [--rate HZ=8000] [--clients N[,N…]=1,100] [--seconds S=5]
//                       [--quatd PATH] [--quatd-arg ARG]... [--syscalls] [--only quatd|relay]
#include <fcntl.h>
#include <pty.h>
#include <signal.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/timerfd.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/connection.hpp"
#include "quatd/drivers/protocols/imuf.hpp"

namespace {

std::int64_t fanout_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// utime + stime of every thread of `pid`, seconds.
double process_cpu_s(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (s.empty()) return 0.0;
  std::istringstream f(s.substr(s.rfind(')') + 2));
  std::vector<std::string> fields;
  for (std::string x; f >> x && fields.size() < 13;)
    fields.push_back(x);
  if (fields.size() < 13) return 0.0;
  return (std::stod(fields[11]) + std::stod(fields[12])) /
         static_cast<double>(sysconf(_SC_CLK_TCK));
}

/// The emulated device: IMUF SAMPLE frames written to a pty master at `rate_hz` from a thread
/// of its own (absolute timerfd deadlines; a late wake-up writes every frame that is due).
class PtyDevice {
 public:
  explicit PtyDevice(double rate_hz) : period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)) {
    char name[256];
    termios raw{};
    cfmakeraw(&raw);
    if (openpty(&master_, &slave_, name, &raw, nullptr) != 0) {
      std::perror("openpty");
      std::exit(1);
    }
    path_ = name;
    // Not for the processes started here: quatd must be the pty's only reader.
    ::fcntl(master_, F_SETFD, FD_CLOEXEC);
    // A reader that stops (a stopped daemon) must not block the device thread in write().
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    ::fcntl(slave_, F_SETFD, FD_CLOEXEC);
    quatd::drivers::protocols::ProtocolOptions o;
    o.nominal_rate_hz = rate_hz;
    encoder_ = quatd::drivers::protocols::imuf::make_encoder(o);
    thread_ = std::thread([this] { run(); });
  }
  ~PtyDevice() {
    stop_ = true;
    thread_.join();
    ::close(master_);
    ::close(slave_);
  }
  PtyDevice(const PtyDevice&) = delete;
  PtyDevice& operator=(const PtyDevice&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::uint64_t written() const { return written_.load(); }
  /// Frames the pty would not take (its reader fell behind by a whole pty buffer).
  [[nodiscard]] std::uint64_t refused() const { return refused_.load(); }

 private:
  void run() {
    const int tfd = ::timerfd_create(CLOCK_MONOTONIC, 0);
    const std::int64_t t0 = fanout_now_ns();
    itimerspec its{};
    its.it_value = {static_cast<time_t>(t0 / 1'000'000'000), t0 % 1'000'000'000};
    its.it_interval = {0, period_ns_};
    ::timerfd_settime(tfd, TFD_TIMER_ABSTIME, &its, nullptr);
    std::vector<std::uint8_t> out = encoder_->describe();
    std::uint64_t k = 0;
    while (!stop_) {
      std::uint64_t ticks = 0;
      if (::read(tfd, &ticks, sizeof ticks) != sizeof ticks) continue;
      for (std::uint64_t i = 0; i < ticks; ++i, ++k) {
        quatd::drivers::protocols::DeviceSample s;
        s.t_dev_ns = static_cast<std::int64_t>(k) * period_ns_;
        s.gyro = {0.01, -0.02, 0.3};
        s.accel = {0.1, -0.05, 9.81};
        s.mag = quatd::fusion::Vec3{20.0, 5.0, -40.0};
        encoder_->encode(s, out);
      }
      std::size_t done = 0;
      while (done < out.size()) {
        const ssize_t n = ::write(master_, out.data() + done, out.size() - done);
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
      }
      if (done < out.size()) refused_ += ticks;
      written_ += ticks;
      out.clear();
    }
    ::close(tfd);
  }
  std::int64_t period_ns_;
  int master_ = -1;
  int slave_ = -1;  // kept open so that the slave never hangs up between readers
  std::string path_;
  std::unique_ptr<quatd::drivers::protocols::Encoder> encoder_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> refused_{0};
  std::thread thread_;
};

/// What the clients got: records (quatd: 56-byte binary frames) or bytes (relay).
struct Received {
  std::atomic<std::uint64_t> units{0};
  std::atomic<std::uint64_t> gaps{0};  ///< records missing between consecutive seq, all clients
};

/// Reads every fd until `stop`; `frames`: split 56-byte binary records and count seq gaps
/// (little-endian seq at byte 8, x86-64 and aarch64 hosts).
void receive(const std::vector<int>& fds, bool frames, const std::atomic<bool>& stop,
             Received& got) {
  const int ep = ::epoll_create1(0);
  for (std::size_t i = 0; i < fds.size(); ++i) {
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = i;
    ::epoll_ctl(ep, EPOLL_CTL_ADD, fds[i], &ev);
  }
  std::vector<std::string> bufs(fds.size());
  std::vector<std::int64_t> last_seq(fds.size(), -1);
  std::vector<char> chunk(1 << 16);
  while (!stop) {
    epoll_event evs[128];
    const int n = ::epoll_wait(ep, evs, 128, 50);
    for (int e = 0; e < n; ++e) {
      const std::size_t i = evs[e].data.u64;
      const ssize_t r = ::recv(fds[i], chunk.data(), chunk.size(), MSG_DONTWAIT);
      if (r <= 0) continue;
      if (!frames) {
        got.units += static_cast<std::uint64_t>(r);
        continue;
      }
      std::string& b = bufs[i];
      b.append(chunk.data(), static_cast<std::size_t>(r));
      constexpr std::size_t kSize = 56;
      std::size_t pos = 0;
      for (; b.size() - pos >= kSize; pos += kSize) {
        // Only the magic and the seq are looked at (docs/protocol.md "Binary frames"): the
        // receiver is to cost about what the relay's byte counting costs, not to decode.
        if (std::memcmp(b.data() + pos, quatd::client::kFrameMagic.data(), 4) != 0) continue;
        std::uint64_t le = 0;
        std::memcpy(&le, b.data() + pos + 8, sizeof le);
        const auto seq = static_cast<std::int64_t>(le);
        if (last_seq[i] >= 0 && seq > last_seq[i] + 1)
          got.gaps += static_cast<std::uint64_t>(seq - last_seq[i] - 1);
        last_seq[i] = seq;
        ++got.units;
      }
      b.erase(0, pos);
    }
  }
  ::close(ep);
}

/// perf trace -s on `pid` while it lives; calls per system call name, all threads summed.
class SyscallCount {
 public:
  explicit SyscallCount(pid_t pid) : out_(fmt::format("/tmp/serial-fanout-perf-{}.txt", pid)) {
    const std::string p = std::to_string(pid);  // no allocation after a fork with threads
    perf_ = ::fork();
    if (perf_ == 0) {
      ::execlp("perf", "perf", "trace", "-s", "-p", p.c_str(), "-o", out_.c_str(), nullptr);
      std::_Exit(127);
    }
  }
  std::map<std::string, std::uint64_t> stop() {
    ::kill(perf_, SIGINT);
    int status = 0;
    ::waitpid(perf_, &status, 0);
    std::map<std::string, std::uint64_t> calls;
    std::ifstream in(out_);
    const std::regex row(R"(^\s+([a-z_0-9]+)\s+(\d+)\s+(\d+)\s+[\d.]+\s)");
    for (std::string line; std::getline(in, line);) {
      std::smatch m;
      if (std::regex_search(line, m, row)) calls[m[1]] += std::stoull(m[2]);
    }
    ::unlink(out_.c_str());
    return calls;
  }

 private:
  std::string out_;
  pid_t perf_ = -1;
};

/// Everything counted over the CPU window only (the perf-trace window slows the traced
/// process down: what it loses then says nothing about the untraced run).
struct Figures {
  double cpu_us_per_sample = 0;
  std::uint64_t samples = 0;   ///< written by the device
  std::uint64_t received = 0;  ///< records (quatd) or bytes (relay), all clients
  std::uint64_t gaps = 0;
  std::uint64_t refused = 0;
  std::map<std::string, std::uint64_t> syscalls;
  std::uint64_t syscall_samples = 0;
};

/// Warm-up, a CPU window, then (with `syscalls`) a perf-trace window; stops `pid`.
Figures measure(pid_t pid, PtyDevice& dev, const std::vector<int>& fds, bool frames, double seconds,
                bool syscalls) {
  std::atomic<bool> stop{false};
  Received got;
  std::thread rx([&] { receive(fds, frames, stop, got); });
  std::this_thread::sleep_for(std::chrono::seconds(1));
  Figures f;
  const double c0 = process_cpu_s(pid);
  const std::uint64_t s0 = dev.written(), u0 = got.units, g0 = got.gaps, r0 = dev.refused();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double c1 = process_cpu_s(pid);
  f.samples = dev.written() - s0;
  f.received = got.units - u0;
  f.gaps = got.gaps - g0;
  f.refused = dev.refused() - r0;
  f.cpu_us_per_sample = f.samples ? (c1 - c0) * 1e6 / static_cast<double>(f.samples) : 0.0;
  if (syscalls) {
    SyscallCount perf(pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // perf attaches
    const std::uint64_t t0 = dev.written();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    f.syscalls = perf.stop();
    f.syscall_samples = dev.written() - t0;
  }
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
  stop = true;
  rx.join();
  return f;
}

Figures run_quatd(const std::string& quatd, const std::vector<std::string>& extra, double rate_hz,
                  int clients, double seconds, bool syscalls) {
  PtyDevice dev(rate_hz);
  const std::string sock = fmt::format("/tmp/quatd-serial-fanout-{}.sock", ::getpid());
  const std::string log = fmt::format("/tmp/quatd-serial-fanout-{}.log", ::getpid());
  std::vector<std::string> args = {quatd,
                                   "--source",
                                   "serial:" + dev.path() + "?protocol=imuf",
                                   "--socket",
                                   sock,
                                   "--log-level",
                                   "warn",
                                   "--log-target",
                                   "stderr",
                                   "--max-clients",
                                   std::to_string(clients + 8)};
  if (::geteuid() == 0) args.push_back("--allow-root");
  args.insert(args.end(), extra.begin(), extra.end());
  // Built before the fork: the device thread may hold the allocator's lock at that instant.
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int err = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(err, 2);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  std::vector<quatd::client::Connection> conns;
  std::vector<int> fds;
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
    fds.push_back(conns.back().fd());
  }
  Figures f = measure(pid, dev, fds, true, seconds, syscalls);
  ::unlink(log.c_str());
  return f;
}

/// The bare relay: a process that waits in epoll for the pty (VMIN=1, non-blocking, as quatd
/// reads it), reads what is there and writes those bytes to each of `clients` sockets.
Figures run_relay(double rate_hz, int clients, double seconds, bool syscalls) {
  PtyDevice dev(rate_hz);
  std::vector<int> ours, theirs;
  for (int i = 0; i < clients; ++i) {
    int sv[2];
    ::socketpair(AF_UNIX, SOCK_STREAM, 0, sv);
    ours.push_back(sv[0]);
    theirs.push_back(sv[1]);
  }
  std::vector<std::uint8_t> buf(4096);  // allocated before the fork (see run_quatd)
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const int fd : theirs)
      ::close(fd);
    const int in = ::open(dev.path().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    termios t{};
    tcgetattr(in, &t);
    cfmakeraw(&t);
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    tcsetattr(in, TCSANOW, &t);
    const int ep = ::epoll_create1(0);
    epoll_event ev{};
    ev.events = EPOLLIN;
    ::epoll_ctl(ep, EPOLL_CTL_ADD, in, &ev);
    for (;;) {
      epoll_event got{};
      if (::epoll_wait(ep, &got, 1, -1) != 1) continue;
      const ssize_t n = ::read(in, buf.data(), buf.size());
      if (n <= 0) continue;
      for (const int fd : ours)
        [[maybe_unused]] const auto w =
            ::send(fd, buf.data(), static_cast<std::size_t>(n), MSG_DONTWAIT | MSG_NOSIGNAL);
    }
  }
  for (const int fd : ours)
    ::close(fd);
  Figures f = measure(pid, dev, theirs, false, seconds, syscalls);
  for (const int fd : theirs)
    ::close(fd);
  return f;
}

void print_syscalls(const char* who, const Figures& f) {
  if (f.syscalls.empty() || f.syscall_samples == 0) return;
  std::vector<std::pair<std::uint64_t, std::string>> v;
  std::uint64_t total = 0;
  for (const auto& [name, calls] : f.syscalls) {
    v.emplace_back(calls, name);
    total += calls;
  }
  std::sort(v.rbegin(), v.rend());
  const auto per = [&](std::uint64_t c) {
    return static_cast<double>(c) / static_cast<double>(f.syscall_samples);
  };
  std::string line = fmt::format("  {} syscalls/sample {:.2f}:", who, per(total));
  for (const auto& [calls, name] : v)
    if (per(calls) >= 0.005) line += fmt::format(" {} {:.3f}", name, per(calls));
  std::printf("%s\n", line.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  double rate = 8000, seconds = 5;
  std::vector<int> client_counts{1, 100};
  std::string quatd = QUATD_PATH, only;
  std::vector<std::string> quatd_args;
  bool syscalls = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "serial_fanout_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--rate") {
      rate = std::atof(value().c_str());
    } else if (a == "--seconds") {
      seconds = std::atof(value().c_str());
    } else if (a == "--clients") {
      client_counts.clear();
      std::stringstream ss(value());
      for (std::string x; std::getline(ss, x, ',');)
        client_counts.push_back(std::atoi(x.c_str()));
    } else if (a == "--quatd") {
      quatd = value();
    } else if (a == "--quatd-arg") {
      quatd_args.push_back(value());
    } else if (a == "--only") {
      only = value();
    } else if (a == "--syscalls") {
      syscalls = true;
    } else {
      std::fprintf(stderr,
                   "usage: serial_fanout_bench [--rate HZ] [--clients N,…] [--seconds S] "
                   "[--quatd PATH] [--quatd-arg ARG]... [--syscalls] [--only quatd|relay]\n");
      return 2;
    }
  }
  if (rate <= 0 || seconds <= 0 || client_counts.empty()) {
    std::fprintf(stderr, "serial_fanout_bench: rate, seconds and clients must be positive\n");
    return 2;
  }
  ::signal(SIGPIPE, SIG_IGN);
  std::printf("IMUF on a pty at %.0f Hz, %.1f s windows; quatd %s\n", rate, seconds, quatd.c_str());
  std::printf(
      "| clients | relay CPU/sample | quatd CPU/sample | ratio | samples written | quatd records "
      "per client | seq gaps |\n"
      "|---|---|---|---|---|---|---|\n");
  for (const int n : client_counts) {
    Figures r, q;
    if (only != "quatd") r = run_relay(rate, n, seconds, syscalls);
    if (only != "relay") q = run_quatd(quatd, quatd_args, rate, n, seconds, syscalls);
    std::printf("| %d | %.2f µs | %.2f µs | %.2f | %llu | %llu | %llu |\n", n, r.cpu_us_per_sample,
                q.cpu_us_per_sample,
                r.cpu_us_per_sample > 0 ? q.cpu_us_per_sample / r.cpu_us_per_sample : 0.0,
                static_cast<unsigned long long>(q.samples),
                static_cast<unsigned long long>(q.received / static_cast<unsigned>(n)),
                static_cast<unsigned long long>(q.gaps));
    print_syscalls("relay", r);
    print_syscalls("quatd", q);
    if (r.refused || q.refused)
      std::printf("  the pty refused samples (its reader fell behind): relay %llu, quatd %llu\n",
                  static_cast<unsigned long long>(r.refused),
                  static_cast<unsigned long long>(q.refused));
    std::fflush(stdout);
  }
  return 0;
}
