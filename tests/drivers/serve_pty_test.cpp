// SPDX-License-Identifier: MIT
// quatctl serve-pty: the pacing arithmetic, and the real command streaming a log through a
// pty into SerialSource. Every wait is bounded; no assertion depends on timing.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "../../quatctl/pacing.hpp"
#include "../recording/temp_file.hpp"
#include "quatd/drivers/serial/serial_source.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "run_process.hpp"

namespace quatd::quatctl {
namespace {

TEST(Pacer, SchedulesEachSampleAtItsLogOffsetOverTheSpeed) {
  const Pacer p(1'000'000'000, 30'000'000'000, 2.0);
  EXPECT_EQ(p.due_ns(30'000'000'000), 1'000'000'000);
  EXPECT_EQ(p.due_ns(30'003'500'000), 1'001'750'000);
  // Absolute deadlines: the 10 000th sample is due at exactly its offset, however the earlier
  // sleeps went.
  EXPECT_EQ(p.due_ns(30'000'000'000 + 10'000 * 3'500'000LL), 1'000'000'000 + 17'500'000'000);
  const Pacer slow(0, 0, 0.5);
  EXPECT_EQ(slow.due_ns(1'000), 2'000);
}

TEST(Pacer, LoopsWithOneMeanPeriodBetweenPasses) {
  // 11 rows 10 ms apart span 100 ms; the next pass starts 110 ms after the first row.
  EXPECT_EQ(loop_span_ns(5'000'000'000, 5'100'000'000, 11), 110'000'000);
  EXPECT_EQ(loop_span_ns(0, 0, 1), 1'000'000);
}

// Runs quatctl with stdout on a pipe; kills it in the destructor if still running.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    int fds[2];
    if (pipe(fds) != 0) std::abort();
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      close(fds[0]);
      std::vector<char*> argv;
      for (auto& a : args)
        argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(out_);
  }
  // The first line of output, waiting at most 5 s.
  std::string first_line() {
    std::string line;
    for (int i = 0; i < 500; ++i) {
      pollfd p{out_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      char c = 0;
      if (::read(out_, &c, 1) != 1) break;
      if (c == '\n') return line;
      line += c;
    }
    return line;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  // The exit status, waiting at most `ms`; -1 when still running.
  int wait_exit(int ms) {
    for (int i = 0; i < ms / 10; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      usleep(10'000);
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  bool exited_ = false;
};

TEST(ServePty, StreamsALogThatSerialSourceReceivesIntact) {
  // A 300-row excerpt of the committed log, replayed at 4× (about 0.26 s).
  testing::TempDir dir;
  const std::string log = dir.file("short.csv");
  {
    std::ifstream in(std::string(QUATD_SOURCE_DIR) + "/data/broad_21_fast_combined_30-60s.csv");
    std::ofstream out(log);
    std::string line;
    int data_rows = 0;
    while (std::getline(in, line) && data_rows < 300) {
      out << line << '\n';
      if (!line.empty() && line[0] != '#' && line[0] != 't') ++data_rows;
    }
  }
  Child child({QUATCTL_PATH, "serve-pty", log, "--protocol", "imuf", "--speed", "0"});
  const std::string pty = child.first_line();
  ASSERT_EQ(pty.rfind("/dev/pts/", 0), 0u) << "first line: '" << pty << "'";

  drivers::ManualClock clock(1'000'000'000);
  auto source = drivers::make_serial_source(
      drivers::SourceUri::parse("serial:" + pty + "?protocol=imuf"), clock, nullptr);
  std::vector<drivers::Sample> samples;
  // --speed 0 waits for a reader, so every sample arrives; then the tool exits and the pty
  // hangs up.
  for (int i = 0; i < 1000 && source->state() != drivers::SourceState::kReconnecting; ++i) {
    clock.advance(10'000'000);
    source->step(clock.now_ns(), samples);
    if (const int fd = source->poll_fd(); fd >= 0) {
      pollfd p{fd, POLLIN, 0};
      ::poll(&p, 1, 20);
    }
  }
  EXPECT_EQ(child.wait_exit(5000), 0);
  ASSERT_EQ(samples.size(), 300u);
  // Row 1 of the log: 30.002000,0.003195698,0.003195698,-0.005326745,0.1203713,0.1845472,...
  EXPECT_EQ(samples[0].gyro.z, static_cast<double>(-0.005326745F));
  EXPECT_EQ(samples[0].accel.y, static_cast<double>(0.1845472F));
  EXPECT_EQ(source->state(), drivers::SourceState::kReconnecting);
}

TEST(ServePty, ASignalEndsTheStreamAndRemovesTheLink) {
  for (const int sig : {SIGTERM, SIGINT, SIGHUP}) {
    testing::TempDir dir;
    const std::string link = dir.file("imu");
    Child child({QUATCTL_PATH, "serve-pty",
                 std::string(QUATD_SOURCE_DIR) + "/data/broad_21_fast_combined_30-60s.csv",
                 "--protocol", "csv", "--loop", "--link", link});
    const std::string pty = child.first_line();
    ASSERT_EQ(pty.rfind("/dev/pts/", 0), 0u) << "first line: '" << pty << "'";
    ASSERT_EQ(std::filesystem::read_symlink(link).string(), pty);
    child.signal(sig);
    EXPECT_EQ(child.wait_exit(5000), 0) << "signal " << sig;
    EXPECT_FALSE(std::filesystem::is_symlink(link)) << "signal " << sig;
  }
}

// serve-pty of the bundled recording as CSV lines, waiting for a reader (--speed 0).
Child serve_bundled_log_as_csv() {
  return Child({QUATCTL_PATH, "serve-pty",
                std::string(QUATD_SOURCE_DIR) + "/data/broad_21_fast_combined_30-60s.csv",
                "--protocol", "csv", "--speed", "0"});
}

TEST(ReadSerial, WritesTheSamplesServePtyServesAsALog) {
  testing::TempDir dir;
  Child server = serve_bundled_log_as_csv();
  const std::string pty = server.first_line();
  ASSERT_EQ(pty.rfind("/dev/pts/", 0), 0u) << "first line: '" << pty << "'";
  const std::string out = dir.file("read.csv");
  Child reader({QUATCTL_PATH, "read-serial", "serial:" + pty + "?protocol=csv", "--count", "50",
                "--seconds", "20", "-o", out});
  ASSERT_EQ(reader.wait_exit(20000), 0);
  std::ifstream in(out);
  std::string line;
  int rows = 0;
  std::string first_row;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 't') continue;
    if (rows++ == 0) first_row = line;
  }
  EXPECT_EQ(rows, 50);
  // The log's first row has gx = 0.003195698 and ax = 0.1203713 (CSV keeps 9 digits).
  EXPECT_NE(first_row.find(",0.003195698,"), std::string::npos) << first_row;
  EXPECT_NE(first_row.find(",0.1203713,"), std::string::npos) << first_row;
}

TEST(ReadSerial, NothingDecodedIsAFailureAndLeavesNoLog) {
  testing::TempDir dir;
  // CSV lines read as IMUF frames: bytes arrive, no sample decodes.
  Child server = serve_bundled_log_as_csv();
  const std::string pty = server.first_line();
  ASSERT_EQ(pty.rfind("/dev/pts/", 0), 0u) << "first line: '" << pty << "'";
  const std::string out = dir.file("read.csv");
  const auto r =
      testing::run_process({QUATCTL_PATH, "read-serial", "serial:" + pty + "?protocol=imuf",
                            "--seconds", "1", "-o", out},
                           20);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no sample decoded"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(ReadSerial, RejectsAUriThatIsNotSerialWithStatus2) {
  Child reader({QUATCTL_PATH, "read-serial", "replay:/tmp/x.csv"});
  EXPECT_EQ(reader.wait_exit(5000), 2);
  Child typo({QUATCTL_PATH, "read-serial", "serial:/dev/ttyUSB0?protocol=csv&bud=9600"});
  EXPECT_EQ(typo.wait_exit(5000), 2);
}

// Reads `n` data lines from the pty (opened here, closed at return), ≤ 5 s; returns their t_us.
std::vector<long long> read_csv_times(const std::string& pty, int n) {
  std::vector<long long> t;
  const int fd = ::open(pty.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return t;
  std::string line;
  for (int i = 0; i < 500 && static_cast<int>(t.size()) < n; ++i) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 10) <= 0) continue;
    char buf[256];
    const ssize_t got = ::read(fd, buf, sizeof buf);
    for (ssize_t k = 0; k < got && static_cast<int>(t.size()) < n; ++k) {
      if (buf[k] != '\n') {
        line += buf[k];
        continue;
      }
      // A line cut by an earlier reader's departure has no leading "t_us," — skip it.
      long long v = 0;
      const auto [ptr, ec] = std::from_chars(line.data(), line.data() + line.size(), v);
      if (ec == std::errc() && ptr != line.data() && *ptr == ',' && line.find('*') != line.npos)
        t.push_back(v);
      line.clear();
    }
  }
  ::close(fd);
  return t;
}

TEST(ServePty, LoopsWithIncreasingDeviceTimeAndSurvivesAReaderThatLeaves) {
  testing::TempDir dir;
  const std::string log = dir.write("three.csv",
                                    "t,gx,gy,gz,ax,ay,az\n"
                                    "1.000,0,0,0,0,0,9.8\n"
                                    "1.010,0,0,0,0,0,9.8\n"
                                    "1.020,0,0,0,0,0,9.8\n");
  Child child({QUATCTL_PATH, "serve-pty", log, "--protocol", "csv", "--loop", "--speed", "0"});
  const std::string pty = child.first_line();
  ASSERT_EQ(pty.rfind("/dev/pts/", 0), 0u) << "first line: '" << pty << "'";
  const auto first = read_csv_times(pty, 7);
  ASSERT_EQ(first.size(), 7u);
  // The first reader may join mid-line; from its second line on, 10 ms apart, across passes.
  for (std::size_t i = 2; i < first.size(); ++i)
    EXPECT_EQ(first[i] - first[i - 1], 10'000) << i;
  EXPECT_EQ(child.wait_exit(50), -1) << "a reader that closes must not end serve-pty";
  const auto second = read_csv_times(pty, 5);
  ASSERT_GE(second.size(), 3u);
  EXPECT_GT(second.back(), first.back());
  EXPECT_EQ(child.wait_exit(50), -1);
}

TEST(SerialEndToEnd, QuatdRecordsWhatAnEmulatedSerialDeviceSends) {
  // serve-pty (waiting for its reader) → quatd with a serial: source (opened once a client
  // watches) → quatctl record: the recorded samples are the log's, to float32 resolution.
  testing::TempDir dir;
  const std::string log = std::string(QUATD_SOURCE_DIR) + "/data/broad_21_fast_combined_30-60s.csv";
  const std::string link = dir.file("imu"), sock = dir.file("q.sock"), out = dir.file("rec.csv");
  Child device(
      {QUATCTL_PATH, "serve-pty", log, "--protocol", "imuf", "--speed", "0", "--link", link});
  ASSERT_EQ(device.first_line().rfind("/dev/pts/", 0), 0u);
  std::vector<std::string> args = {QUATD_PATH,
                                   "--source",
                                   "serial:" + link + "?protocol=imuf",
                                   "--socket",
                                   sock,
                                   "--log-target",
                                   "stderr",
                                   "--wait-clients",
                                   "1"};
  if (::geteuid() == 0) args.push_back("--allow-root");
  Child daemon(args);
  for (int i = 0; i < 500 && !std::filesystem::exists(sock); ++i)
    usleep(10'000);
  ASSERT_TRUE(std::filesystem::exists(sock));
  Child record({QUATCTL_PATH, "record", out, "--socket", sock, "--count", "300", "-q"});
  ASSERT_EQ(record.wait_exit(20000), 0);

  recording::Reader orig(log);
  recording::Reader rec(out);
  const recording::ImuColumns oc(orig.header(), log);
  const recording::ImuColumns rc(rec.header(), out);
  const auto f = [](double v) { return static_cast<double>(static_cast<float>(v)); };
  std::size_t n = 0;
  while (const auto* row2 = rec.next()) {
    const auto* row = orig.next();
    ASSERT_NE(row, nullptr);
    const auto a = oc.record(*row);
    const auto b = rc.record(*row2);
    ASSERT_EQ(b.gyro.x, f(a.gyro.x)) << n;
    ASSERT_EQ(b.accel.z, f(a.accel.z)) << n;
    ASSERT_TRUE(b.mag) << n;
    ASSERT_EQ(b.mag->y, f(a.mag->y)) << n;
    ++n;
  }
  EXPECT_EQ(n, 300u);
}

TEST(ServePty, RejectsAnUnknownProtocolWithStatus2) {
  Child child({QUATCTL_PATH, "serve-pty", std::string(QUATD_SOURCE_DIR) + "/data/README.md",
               "--protocol", "nmea"});
  EXPECT_EQ(child.wait_exit(5000), 2);
}

}  // namespace
}  // namespace quatd::quatctl
