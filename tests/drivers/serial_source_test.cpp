// SPDX-License-Identifier: MIT
// SerialSource end to end: a device emulated on a pty streams a recorded log in each protocol;
// unplug and replug at the same (symlink) path; garbage and corrupt frames mid-stream.
// Every wait is a bounded poll; the source runs on a manual clock.
#include "quatd/drivers/serial/serial_source.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/ostream_sink.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <numbers>
#include <sstream>

#include "../recording/temp_file.hpp"
#include "../sim/source_checks.hpp"
#include "pty_pair.hpp"
#include "quatd/drivers/protocols/protocol_table.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::drivers::serial {
namespace {

using protocols::DeviceSample;
using ::testing::HasSubstr;

std::vector<DeviceSample> log_excerpt(std::size_t rows) {
  recording::Reader reader(std::string(QUATD_SOURCE_DIR) +
                           "/data/broad_21_fast_combined_30-60s.csv");
  const recording::ImuColumns cols(reader.header(), reader.path());
  std::vector<DeviceSample> out;
  while (const auto* row = reader.next()) {
    const auto r = cols.record(*row);
    DeviceSample s;
    s.t_dev_ns = recording::seconds_to_ns(r.t_s);
    s.gyro = r.gyro;
    s.accel = r.accel;
    s.mag = r.mag;
    out.push_back(s);
    if (out.size() == rows) break;
  }
  return out;
}

struct Harness {
  explicit Harness(const std::string& uri_text) : clock(1'000'000'000) {
    sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_text);
    logger = std::make_shared<spdlog::logger>("drivers.serial", sink);
    source = make_serial_source(SourceUri::parse(uri_text), clock, logger);
  }
  // Steps (advancing the clock 10 ms a step, waiting ≤ 20 ms on the fd) until `done` or
  // `max_steps`; returns whether `done` became true.
  bool run_until(const std::function<bool()>& done, int max_steps = 300) {
    for (int i = 0; i < max_steps; ++i) {
      if (done()) return true;
      clock.advance(10'000'000);
      source->step(clock.now_ns(), samples);
      if (const int fd = source->poll_fd(); fd >= 0) {
        pollfd p{fd, POLLIN, 0};
        ::poll(&p, 1, 20);
      }
    }
    return done();
  }
  // Writes `bytes` to the device side as fast as the pty takes them while stepping, until
  // everything is written and `done`; bounded like run_until.
  bool stream(const testing::PtyPair& pty, std::span<const std::uint8_t> bytes,
              const std::function<bool()>& done, int max_steps = 1000) {
    std::size_t sent = 0;
    return run_until(
        [&] {
          while (sent < bytes.size()) {
            const ssize_t n = ::write(pty.master(), bytes.data() + sent,
                                      std::min<std::size_t>(bytes.size() - sent, 1024));
            if (n <= 0) break;
            sent += static_cast<std::size_t>(n);
          }
          return sent == bytes.size() && done();
        },
        max_steps);
  }
  std::uint64_t counter(std::string_view name) const { return sim::counter(*source, name); }

  std::ostringstream log_text;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink;
  std::shared_ptr<spdlog::logger> logger;
  ManualClock clock;
  std::unique_ptr<Source> source;
  std::vector<Sample> samples;
};

std::vector<std::uint8_t> encode(const std::string& protocol, const protocols::ProtocolOptions& o,
                                 std::span<const DeviceSample> in, bool with_describe) {
  auto enc = protocols::find_protocol(protocol)->make_encoder(o);
  std::vector<std::uint8_t> b;
  if (with_describe) b = enc->describe();
  for (const auto& s : in)
    enc->encode(s, b);
  return b;
}

// Steps until the port is open, so that bytes written next are read by the source.
void open_source(Harness& h) {
  ASSERT_TRUE(h.run_until([&] { return h.source->state() == SourceState::kStreaming; }))
      << h.log_text.str();
}

struct ProtocolCase {
  std::string name;
  std::string options;
  double gyro_tol, accel_tol, mag_tol;
  // ctest and gtest print the case by its name, not as a dump of its bytes.
  friend void PrintTo(const ProtocolCase& c, std::ostream* os) { *os << c.name; }
};

class SerialSourceProtocols : public ::testing::TestWithParam<ProtocolCase> {};

TEST_P(SerialSourceProtocols, StreamsALogFromAnEmulatedDeviceWithinTheProtocolsResolution) {
  const auto& pc = GetParam();
  testing::PtyPair pty;
  testing::TempDir dir;
  const auto link = dir.file("imu");
  std::filesystem::create_symlink(pty.slave_path(), link);
  Harness h("serial:" + link + "?protocol=" + pc.name + pc.options);
  open_source(h);
  pty.close_slave();  // only the source holds the slave now

  const auto log = log_excerpt(400);
  protocols::ProtocolOptions o;
  o.mag_ut_per_lsb = 0.01;
  o.nominal_rate_hz = 285.714286;
  const auto bytes = encode(pc.name, o, log, true);
  // Every sample arrives: a WitMotion cycle ends at its mag frame once the first is learned.
  const std::size_t want = log.size();
  ASSERT_TRUE(h.stream(pty, bytes, [&] { return h.samples.size() >= want; })) << h.samples.size();
  ASSERT_EQ(h.samples.size(), want);
  for (std::size_t i = 0; i < want; ++i) {
    const auto& got = h.samples[i];
    const auto& w = log[i];
    ASSERT_NEAR(got.gyro.x, w.gyro.x, pc.gyro_tol) << i;
    ASSERT_NEAR(got.gyro.z, w.gyro.z, pc.gyro_tol) << i;
    ASSERT_NEAR(got.accel.y, w.accel.y, pc.accel_tol) << i;
    ASSERT_NEAR(got.accel.z, w.accel.z, pc.accel_tol) << i;
    ASSERT_TRUE(got.mag) << i;
    ASSERT_NEAR(got.mag->x, w.mag->x, pc.mag_tol) << i;
    if (i > 0) {
      ASSERT_GT(got.t_ns, h.samples[i - 1].t_ns) << i;
    }
  }
  EXPECT_EQ(h.counter("samples"), want);
  EXPECT_EQ(h.counter("bytes"), bytes.size());
  EXPECT_EQ(h.counter("bad_frames"), 0u);
  EXPECT_EQ(h.counter("lost"), 0u);
  EXPECT_EQ(h.source->state(), SourceState::kStreaming);
}

constexpr double kRad = std::numbers::pi / 180.0;
INSTANTIATE_TEST_SUITE_P(
    AllProtocols, SerialSourceProtocols,
    ::testing::Values(
        // Half a count: ±2000 °/s and ±16 g over 32768 counts; mag 0.01 µT per count.
        ProtocolCase{"witmotion", "&mag_ut_per_lsb=0.01", 1000.0 * kRad / 32768 + 1e-12,
                     8.0 * 9.80665 / 32768 + 1e-12, 0.005 + 1e-12},
        // float32: relative 6e-8 of values below 50.
        ProtocolCase{"imuf", "", 5e-6, 5e-6, 5e-6},
        // 9 significant digits.
        ProtocolCase{"csv", "", 1e-7, 1e-7, 1e-7}),
    [](const auto& test_info) { return test_info.param.name; });

TEST(SerialSource, ReconnectsWhenTheDeviceComesBackAtTheSamePath) {
  testing::TempDir dir;
  const auto link = dir.file("imu");
  auto pty = std::make_unique<testing::PtyPair>();
  std::filesystem::create_symlink(pty->slave_path(), link);
  // reopen=any: the "new" device is another pty, which the default would refuse (below).
  Harness h("serial:" + link +
            "?protocol=imuf&reconnect_min_s=0.05&reconnect_max_s=0.2&reopen=any");
  open_source(h);
  pty->close_slave();
  const auto log = log_excerpt(100);
  const std::span<const DeviceSample> first(log.data(), 50), second(log.data() + 50, 50);
  ASSERT_TRUE(
      h.stream(*pty, encode("imuf", {}, first, true), [&] { return h.samples.size() >= 50; }));

  pty->close_master();  // unplug
  ASSERT_TRUE(h.run_until([&] { return h.source->state() == SourceState::kReconnecting; }));
  EXPECT_EQ(h.counter("reconnects"), 1u);
  EXPECT_EQ(h.source->poll_fd(), -1);
  EXPECT_THAT(h.log_text.str(), HasSubstr(link));

  // Plug in a "new" device: a fresh pty, published at the same path.
  auto pty2 = std::make_unique<testing::PtyPair>();
  const auto tmp = dir.file("imu.new");
  std::filesystem::create_symlink(pty2->slave_path(), tmp);
  std::filesystem::rename(tmp, link);
  pty.reset();
  open_source(h);
  pty2->close_slave();
  ASSERT_TRUE(h.stream(*pty2, encode("imuf", {}, second, true), [&] {
    return h.samples.size() >= 100;
  })) << h.samples.size();
  ASSERT_EQ(h.samples.size(), 100u);
  EXPECT_NEAR(h.samples[99].accel.z, log[99].accel.z, 5e-6);
  EXPECT_GT(h.samples[50].t_ns, h.samples[49].t_ns);
  EXPECT_EQ(h.counter("reconnects"), 1u);
}

// A link left dangling by an unplug and then pointed at another terminal (here another pty;
// it could be someone's session) used to be opened, set raw and read.
TEST(SerialSource, ALinkRepointedToAnotherDeviceIsRefusedAndRetried) {
  testing::TempDir dir;
  const auto link = dir.file("imu");
  auto pty = std::make_unique<testing::PtyPair>();
  std::filesystem::create_symlink(pty->slave_path(), link);
  Harness h("serial:" + link + "?protocol=imuf&reconnect_min_s=0.01&reconnect_max_s=0.02");
  open_source(h);
  pty->close_slave();
  // Made while the first pty exists, so that it has another number (a pty freed first may
  // be given its number again, which is the same major/minor: see docs/drivers.md).
  testing::PtyPair other;
  const int owner = other.release_slave();  // the terminal's owner, who must get its input
  ::fcntl(owner, F_SETFL, O_NONBLOCK);
  pty->close_master();  // unplug: the link dangles
  ASSERT_TRUE(h.run_until([&] { return h.source->state() == SourceState::kReconnecting; }));
  std::filesystem::remove(link);
  std::filesystem::create_symlink(other.slave_path(), link);
  const std::string typed = "typed text\n";
  ASSERT_EQ(::write(other.master(), typed.data(), typed.size()),
            static_cast<ssize_t>(typed.size()));
  const auto bytes = h.counter("bytes");
  EXPECT_TRUE(h.run_until([&] { return h.counter("refused") >= 3; })) << h.log_text.str();
  EXPECT_EQ(h.source->state(), SourceState::kReconnecting);
  EXPECT_EQ(h.source->poll_fd(), -1);
  EXPECT_EQ(h.counter("bytes"), bytes);  // nothing of the other terminal was read
  EXPECT_THAT(h.log_text.str(), HasSubstr("refusing device"));
  EXPECT_THAT(h.log_text.str(), HasSubstr("not the device"));
  // Its input is still there for its owner.
  char buf[64] = {};
  EXPECT_EQ(::read(owner, buf, sizeof(buf)), static_cast<ssize_t>(typed.size()));
  ::close(owner);
}

// A child process that makes a pty its controlling terminal (a session, as a shell on a
// terminal is), until it is killed.
class SessionOnPty {
 public:
  SessionOnPty() {
    int ready[2];
    if (::pipe(ready) != 0) std::abort();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setsid();
      // Without O_NOCTTY, a session leader's first terminal becomes its controlling terminal.
      const int fd = ::open(pty_.slave_path().c_str(), O_RDWR);
      const char ok = fd >= 0 ? '1' : '0';
      [[maybe_unused]] const auto n = ::write(ready[1], &ok, 1);
      for (;;)
        ::pause();
    }
    ::close(ready[1]);
    char ok = 0;
    started_ = ::read(ready[0], &ok, 1) == 1 && ok == '1';
    ::close(ready[0]);
  }
  ~SessionOnPty() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  SessionOnPty(const SessionOnPty&) = delete;
  SessionOnPty& operator=(const SessionOnPty&) = delete;
  [[nodiscard]] bool started() const { return started_; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::string& path() const { return pty_.slave_path(); }

 private:
  testing::PtyPair pty_;
  pid_t pid_ = -1;
  bool started_ = false;
};

TEST(SerialSource, NeverTakesATerminalThatIsSomeonesControllingTerminal) {
  SessionOnPty session;
  ASSERT_TRUE(session.started());
  for (const std::string reopen : {"same", "any"}) {
    Harness h("serial:" + session.path() +
              "?protocol=csv&reconnect_min_s=0.01&reconnect_max_s=0.02&reopen=" + reopen);
    EXPECT_TRUE(h.run_until([&] { return h.counter("refused") >= 2; })) << h.log_text.str();
    EXPECT_EQ(h.source->state(), SourceState::kStarting);
    EXPECT_EQ(h.source->poll_fd(), -1);
    EXPECT_THAT(h.log_text.str(),
                HasSubstr(fmt::format("controlling terminal of process {}", session.pid())));
  }
}

TEST(SerialSource, CountsGarbageAndCorruptFramesWithoutStopping) {
  for (const std::string proto : {"witmotion", "imuf", "csv"}) {
    testing::PtyPair pty;
    Harness h("serial:" + pty.slave_path() + "?protocol=" + proto);
    open_source(h);
    const auto log = log_excerpt(60);
    auto enc = protocols::find_protocol(proto)->make_encoder({});
    std::vector<std::uint8_t> b = enc->describe();
    for (std::size_t i = 0; i < log.size(); ++i) {
      std::vector<std::uint8_t> one;
      enc->encode(log[i], one);
      if (i == 20) one[one.size() / 2] ^= 0x10;  // corrupt one frame
      b.insert(b.end(), one.begin(), one.end());
      if (i == 40) {
        const std::uint8_t garbage[] = {0x13, 0x55, 0x00, 0x0A, 0xFF, 0x55, 0x51, 0x0A, 0x00};
        b.insert(b.end(), std::begin(garbage), std::end(garbage));
      }
    }
    const auto bytes = b.size();
    ASSERT_TRUE(h.stream(pty, b, [&] { return h.counter("bytes") >= bytes; })) << proto;
    h.run_until([] { return false; }, 3);  // let the last bytes be parsed
    EXPECT_GE(h.counter("bad_frames"), 1u) << proto;
    // At most the corrupt sample and the one hit by the garbage are lost.
    EXPECT_GE(h.samples.size(), log.size() - 2) << proto;
    EXPECT_LE(h.samples.size(), log.size()) << proto;
    EXPECT_NEAR(h.samples.back().accel.z, log[59].accel.z, 3e-3) << proto;
    EXPECT_EQ(h.source->state(), SourceState::kStreaming) << proto;
  }
}

TEST(SerialSource, SmoothsBurstyArrivalsOfAProtocolWithoutDeviceTime) {
  // A 100 Hz WitMotion module whose cycles reach the host three at a time every 30 ms.
  testing::PtyPair pty;
  Harness h("serial:" + pty.slave_path() + "?protocol=witmotion&rate_hz=100");
  open_source(h);
  const auto log = log_excerpt(300);
  auto enc = protocols::find_protocol("witmotion")->make_encoder({});
  std::size_t sent = 0;
  for (int step = 0; step < 2000 && h.samples.size() + 1 < log.size(); ++step) {
    h.clock.advance(10'000'000);
    if (step % 3 == 2) {
      std::vector<std::uint8_t> burst;
      for (int k = 0; k < 3 && sent < log.size(); ++k)
        enc->encode(log[sent++], burst);
      ASSERT_TRUE(pty.write_all(burst));
      pollfd p{h.source->poll_fd(), POLLIN, 0};
      ::poll(&p, 1, 100);
    }
    h.source->step(h.clock.now_ns(), h.samples);
  }
  ASSERT_GE(h.samples.size(), 290u);
  // Arrival times come in steps of 30 ms; the smoothed ones keep the 10 ms sample spacing
  // (after the first window, while the minimum settles).
  for (std::size_t i = 60; i < h.samples.size(); ++i) {
    const auto dt = h.samples[i].t_ns - h.samples[i - 1].t_ns;
    ASSERT_NEAR(static_cast<double>(dt), 10e6, 0.5e6) << i;
    ASSERT_NE(h.samples[i].flags & kSampleTimeEstimated, 0u);
  }
}

TEST(SerialSource, CountsAStallOnceAndKeepsAskingToBeCalled) {
  testing::PtyPair pty;
  Harness h("serial:" + pty.slave_path() + "?protocol=imuf&stall_s=0.5");
  open_source(h);
  const std::int64_t t0 = h.clock.now_ns();
  auto next = h.source->step(t0, h.samples);
  ASSERT_TRUE(next);
  EXPECT_LE(*next, t0 + 500'000'000) << "the stall check is a deadline";
  EXPECT_EQ(h.counter("stalls"), 0u);
  next = h.source->step(t0 + 600'000'000, h.samples);
  EXPECT_EQ(h.counter("stalls"), 1u);
  ASSERT_TRUE(next);
  EXPECT_GT(*next, t0 + 600'000'000);
  h.source->step(t0 + 700'000'000, h.samples);
  EXPECT_EQ(h.counter("stalls"), 1u) << "one stall, however long it lasts";
  EXPECT_EQ(h.source->state(), SourceState::kStreaming);
}

TEST(SerialSource, RetriesAMissingDeviceWithExponentialBackoff) {
  Harness h("serial:/nonexistent/ttyIMU?protocol=csv&reconnect_min_s=0.1&reconnect_max_s=0.5");
  std::vector<std::int64_t> delays;
  std::int64_t now = h.clock.now_ns();
  for (int i = 0; i < 6; ++i) {
    const auto next = h.source->step(now, h.samples);
    ASSERT_TRUE(next);
    delays.push_back(*next - now);
    now = *next;
  }
  EXPECT_EQ(delays, (std::vector<std::int64_t>{100'000'000, 200'000'000, 400'000'000, 500'000'000,
                                               500'000'000, 500'000'000}));
  EXPECT_EQ(h.source->state(), SourceState::kStarting);
  EXPECT_EQ(h.counter("open_failures"), 6u);
  EXPECT_THAT(h.log_text.str(), HasSubstr("/nonexistent/ttyIMU"));
  // A step before the deadline does not retry.
  EXPECT_EQ(h.source->step(now - 1, h.samples), now);
  EXPECT_EQ(h.counter("open_failures"), 6u);
}

TEST(SerialSourceUri, RejectsBadOptionsNamingTheKey) {
  const auto err = [](const std::string& uri) {
    return sim::uri_error(
        [](const SourceUri& u, const Clock& c) { return make_serial_source(u, c, nullptr); }, uri);
  };
  EXPECT_THAT(err("serial:/dev/ttyUSB0?protocol=imuf&buad=9600"), HasSubstr("buad"));
  EXPECT_THAT(err("serial:/dev/ttyUSB0"), HasSubstr("protocol"));
  EXPECT_THAT(err("serial:/dev/ttyUSB0?protocol=nmea"), HasSubstr("witmotion|imuf|csv"));
  EXPECT_THAT(err("serial:/dev/ttyUSB0?protocol=csv&parity=evn"), HasSubstr("parity"));
  EXPECT_THAT(err("serial:/dev/ttyUSB0?protocol=csv&baud=fast"), HasSubstr("baud"));
  EXPECT_THAT(err("serial:/dev/ttyUSB0?protocol=csv&port=usb"), HasSubstr("port"));
  EXPECT_THAT(err("serial:/dev/ttyUSB0?protocol=witmotion&time=device"), HasSubstr("time"));
  EXPECT_THAT(err("serial:?protocol=csv"), HasSubstr("path"));
  const auto ok = parse_serial_uri(SourceUri::parse(
      "serial:/dev/ttyUSB0?protocol=witmotion&baud=9600&parity=even&stop_bits=2&flow=rtscts"
      "&port=libserialport&gyro_range_dps=500&rate_hz=200"));
  EXPECT_EQ(ok.port.baud, 9600);
  EXPECT_EQ(ok.port.parity, Parity::kEven);
  EXPECT_EQ(ok.port.stop_bits, 2);
  EXPECT_EQ(ok.port.flow, FlowControl::kRtsCts);
  EXPECT_EQ(ok.port.backend, PortBackend::kLibserialport);
  EXPECT_EQ(ok.protocol_options.gyro_range_dps, 500.0);
  EXPECT_EQ(ok.rate_hz, 200.0);
}

}  // namespace
}  // namespace quatd::drivers::serial
