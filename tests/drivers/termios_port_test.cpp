// SPDX-License-Identifier: MIT
// Serial ports on real pseudo-terminals: reads, hang-up, backend choice and error messages.
#include "quatd/drivers/serial/termios_port.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <system_error>

#include "../recording/temp_file.hpp"
#include "../support/syscall_ban.hpp"
#include "pty_pair.hpp"
#include "quatd/drivers/serial/libserialport_port.hpp"
#include "quatd/drivers/serial/serial_port_options.hpp"

namespace quatd::drivers::serial {
namespace {

using ::testing::HasSubstr;

// Reads until `want` bytes came or an error; at most ~2 s of polling.
Result<std::string> read_some(SerialPort& port, std::size_t want) {
  std::string got;
  for (int i = 0; i < 100 && got.size() < want; ++i) {
    std::uint8_t buf[64];
    const auto n = port.read(buf);
    if (!n) return tl::unexpected(n.error());
    got.append(reinterpret_cast<const char*>(buf), *n);
    if (*n == 0) {
      pollfd p{port.fd(), POLLIN, 0};
      ::poll(&p, 1, 20);
    }
  }
  return got;
}

TEST(TermiosPort, ReadsWhatTheOtherSideWrites) {
  testing::PtyPair pty;
  auto port = TermiosPort::adopt(pty.release_slave(), pty.slave_path(), {});
  std::uint8_t buf[16];
  ASSERT_TRUE(port->read(buf));
  EXPECT_EQ(*port->read(buf), 0u) << "nothing waiting: a non-blocking read returns 0";
  const std::string msg("\x55\x51hello\x00\xff", 9);
  ASSERT_TRUE(
      pty.write_all(std::span(reinterpret_cast<const std::uint8_t*>(msg.data()), msg.size())));
  const auto got = read_some(*port, msg.size());
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, msg) << "raw mode passes every byte unchanged";
}

TEST(TermiosPort, WritesReachTheOtherSide) {
  testing::PtyPair pty;
  auto port = TermiosPort::adopt(pty.release_slave(), pty.slave_path(), {});
  const std::uint8_t cmd[] = {0xFF, 0xAA, 0x69, 0x88, 0xB5};
  ASSERT_EQ(port->write(cmd), Result<std::size_t>(5));
  std::uint8_t buf[8]{};
  pollfd p{pty.master(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 2000), 1);
  ASSERT_EQ(::read(pty.master(), buf, sizeof buf), 5);
  EXPECT_EQ(buf[4], 0xB5);
}

TEST(TermiosPort, ReportsAHangUpWhenTheOtherSideCloses) {
  testing::PtyPair pty;
  auto port = TermiosPort::adopt(pty.release_slave(), pty.slave_path(), {});
  const std::uint8_t data[] = {1, 2, 3};
  ASSERT_TRUE(pty.write_all(data));
  ASSERT_EQ(read_some(*port, 3).value_or(""), "\x01\x02\x03");
  pty.close_master();
  const auto r = read_some(*port, 1);
  ASSERT_FALSE(r) << "a closed master must not look like a quiet line";
  EXPECT_TRUE(r.error() == std::errc::io_error || r.error() == std::errc::no_such_device)
      << r.error().message();
}

TEST(TermiosPort, AReadMakesNoPollSoAHangUpIsSeenByTheReadAlone) {
  // One read(2) per read(): a quiet line (EAGAIN on VMIN=1), then the pending bytes, then the
  // hang-up, all without a poll. The child dies of SIGSYS at the first poll/select.
  testing::PtyPair pty;
  auto port = TermiosPort::adopt(pty.release_slave(), pty.slave_path(), {});
  // No waiting call may be used, so bounded loops of reads look for what the pty delivers
  // through its buffer work.
  const auto read_until_not_quiet = [&](std::span<std::uint8_t> buf) {
    Result<std::size_t> n = std::size_t{0};
    for (int i = 0; i < 1'000'000 && n && *n == 0; ++i)
      n = port->read(buf);
    return n;
  };
  const int master = pty.master();
  const auto outcome = testing::run_with_syscalls_banned(
      testing::readiness_syscalls(),
      [&] {
        std::uint8_t buf[16];
        if (port->read(buf) != Result<std::size_t>(0)) return false;
        const std::uint8_t data[] = {7, 8};
        if (::write(master, data, sizeof data) != 2) return false;
        if (read_until_not_quiet(buf) != Result<std::size_t>(2)) return false;
        ::close(master);  // the last copy: the parent closed its own
        const auto gone = read_until_not_quiet(buf);
        // Closing the master hangs the slave up (end-of-file); older kernels read EIO.
        return !gone &&
               (gone.error() == std::errc::io_error || gone.error() == std::errc::no_such_device);
      },
      [&] { pty.close_master(); });
  if (outcome == testing::BanOutcome::kUnavailable)
    GTEST_SKIP() << "seccomp filters are not allowed here: nothing was checked";
  EXPECT_EQ(outcome, testing::BanOutcome::kClean)
      << (outcome == testing::BanOutcome::kBannedCall ? "read() called poll/select"
                                                      : "wrong read results");
}

TEST(ReadNonblocking, EndOfFileIsAHangUpAtOnceAfterThePendingBytes) {
  // A half-closed socket reads end-of-file as a hung-up terminal does (an unplugged USB
  // adapter): not a quiet line to be read again.
  int sv[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK, 0, sv), 0);
  std::uint8_t buf[8];
  EXPECT_EQ(read_nonblocking(sv[0], buf), Result<std::size_t>(0)) << "nothing waiting yet";
  ASSERT_EQ(::write(sv[1], "ab", 2), 2);
  ASSERT_EQ(shutdown(sv[1], SHUT_WR), 0);
  ASSERT_EQ(read_nonblocking(sv[0], buf), Result<std::size_t>(2)) << "pending bytes come first";
  const auto r = read_nonblocking(sv[0], buf);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), std::errc::no_such_device);
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(TermiosPort, AHungUpTerminalReadsAsAHangUp) {
  // What an unplugged USB adapter does: the kernel hangs the terminal up, and every descriptor
  // on it reads end-of-file. TIOCVHANGUP does the same to a pty slave (needs CAP_SYS_ADMIN).
  testing::PtyPair pty;
  auto port = TermiosPort::adopt(pty.release_slave(), pty.slave_path(), {});
  const int other = ::open(pty.slave_path().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(other, 0);
  if (::ioctl(other, TIOCVHANGUP) != 0) {
    ::close(other);
    GTEST_SKIP() << "TIOCVHANGUP needs CAP_SYS_ADMIN: " << std::strerror(errno);
  }
  ::close(other);
  std::uint8_t buf[8];
  const auto r = port->read(buf);
  ASSERT_FALSE(r) << "a hung-up terminal must not look like a quiet line";
  EXPECT_EQ(r.error(), std::errc::no_such_device) << r.error().message();
}

TEST(TermiosPort, NamesThePathWhenItCannotOpen) {
  try {
    TermiosPort::open("/nonexistent/ttyQ9", {});
    FAIL() << "opened a missing device";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/ttyQ9"));
    EXPECT_THAT(e.what(), HasSubstr("No such file or directory"));
  }
  testing::TempDir dir;
  const auto file = dir.write("plain", "not a tty");
  try {
    TermiosPort::open(file, {});
    FAIL() << "configured a regular file";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(file));
    EXPECT_THAT(e.what(), HasSubstr("not a terminal"));
  }
}

TEST(TermiosPort, RefusesANonStandardBaudRateWithAHint) {
  testing::PtyPair pty;
  SerialPortOptions o;
  o.baud = 123456;
  EXPECT_THROW(TermiosPort::open(pty.slave_path(), o), std::system_error);
}

TEST(OpenSerialPort, ChoosesTermiosForAPtyAndASymlinkToOne) {
  testing::PtyPair pty;
  testing::TempDir dir;
  const auto link = dir.file("imu0");
  std::filesystem::create_symlink(pty.slave_path(), link);
  EXPECT_TRUE(is_pseudo_terminal(pty.slave_path()));
  EXPECT_TRUE(is_pseudo_terminal(link));
  EXPECT_FALSE(is_pseudo_terminal(dir.write("file", "")));
  auto port = open_serial_port(link, {});
  EXPECT_THAT(port->describe(), HasSubstr("termios"));
  const std::uint8_t data[] = {42};
  ASSERT_TRUE(pty.write_all(data));
  EXPECT_EQ(read_some(*port, 1).value_or(""), "*");
}

TEST(OpenSerialPort, LibserialportRefusesPtysAsDocumented) {
  // docs/driver-sources.md §3.4: libserialport 0.1.1 looks the device up in /sys/class/tty.
  testing::PtyPair pty;
  SerialPortOptions o;
  o.backend = PortBackend::kLibserialport;
  try {
    open_serial_port(pty.slave_path(), o);
    FAIL() << "libserialport opened a pty";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(pty.slave_path()));
  }
}

TEST(OpenSerialPort, ReportsAMissingDeviceWithItsPath) {
  for (const auto b : {PortBackend::kAuto, PortBackend::kLibserialport}) {
    SerialPortOptions o;
    o.backend = b;
    try {
      open_serial_port("/dev/ttyNOPE7", o);
      FAIL() << to_string(b);
    } catch (const std::system_error& e) {
      EXPECT_THAT(e.what(), HasSubstr("/dev/ttyNOPE7")) << to_string(b);
    }
  }
}

TEST(SerialPortOptions, ParsesOptionValuesAndNamesTheChoices) {
  EXPECT_EQ(parse_parity("even"), Parity::kEven);
  EXPECT_EQ(parse_flow_control("rtscts"), FlowControl::kRtsCts);
  EXPECT_EQ(parse_backend("termios"), PortBackend::kTermios);
  try {
    parse_parity("evn");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("none, odd, even"));
  }
}

}  // namespace
}  // namespace quatd::drivers::serial
