// SPDX-License-Identifier: MIT
// DeviceIdentity on a pty and on a fake sysfs tree laid out as the kernel lays out a USB
// serial adapter (/sys/dev/char/MAJ:MIN → …/usbN/N-P/N-P:1.0/ttyUSB0/tty/ttyUSB0).
#include "quatd/drivers/serial/device_identity.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../recording/temp_file.hpp"
#include "pty_pair.hpp"

namespace quatd::drivers::serial {
namespace {

// A fake sysfs with one USB adapter (vendor:product, optional serial) behind `rdev`.
std::string fake_usb_sysfs(const testing::TempDir& dir, dev_t rdev, const std::string& serial) {
  const std::filesystem::path root = dir.path() / "sys";
  const auto usb = root / "devices/pci0000:00/usb1/1-1";
  const auto tty = usb / "1-1:1.0/ttyUSB0/tty/ttyUSB0";
  std::filesystem::create_directories(tty);
  std::ofstream(usb / "idVendor") << "0403\n";
  std::ofstream(usb / "idProduct") << "6001\n";
  if (!serial.empty()) std::ofstream(usb / "serial") << serial << "\n";
  std::filesystem::create_directories(root / "dev/char");
  std::filesystem::create_symlink(tty,
                                  root / fmt::format("dev/char/{}:{}", major(rdev), minor(rdev)));
  return root.string();
}

TEST(DeviceIdentity, APtyIsItsMajorMinorAndNotUsb) {
  testing::PtyPair pty;
  const auto id = identify_device(pty.slave());
  ASSERT_TRUE(id);
  struct stat st {};
  ASSERT_EQ(::stat(pty.slave_path().c_str(), &st), 0);
  EXPECT_EQ(id->rdev, st.st_rdev);
  EXPECT_TRUE(id->usb.empty());
  EXPECT_EQ(id->describe(), fmt::format("{}:{}", major(st.st_rdev), minor(st.st_rdev)));
}

TEST(DeviceIdentity, AFileIsNoDevice) {
  testing::TempDir dir;
  const int fd = ::open(dir.write("f", "x").c_str(), O_RDONLY | O_CLOEXEC);
  EXPECT_FALSE(identify_device(fd));
  ::close(fd);
}

TEST(DeviceIdentity, TheUsbSerialComesFromSysfs) {
  testing::TempDir dir;
  testing::PtyPair pty;  // any character device; its identity is looked up in the fake tree
  struct stat st {};
  ASSERT_EQ(::stat(pty.slave_path().c_str(), &st), 0);
  const auto id = identify_device(pty.slave(), fake_usb_sysfs(dir, st.st_rdev, "A10K2Q3R"));
  ASSERT_TRUE(id);
  EXPECT_EQ(id->usb, "0403:6001 A10K2Q3R");
  EXPECT_TRUE(id->usb_has_serial);
  EXPECT_NE(id->describe().find("(USB 0403:6001 A10K2Q3R)"), std::string::npos);
}

TEST(DeviceIdentity, SameDeviceByUsbSerialElseByMajorMinor) {
  const DeviceIdentity adapter{makedev(188, 0), "0403:6001 A10K2Q3R", true};
  const DeviceIdentity back_as_usb1{makedev(188, 1), "0403:6001 A10K2Q3R", true};
  const DeviceIdentity other_adapter{makedev(188, 0), "0403:6001 B77", true};
  EXPECT_TRUE(same_device(adapter, back_as_usb1));    // by-id follows it to ttyUSB1
  EXPECT_FALSE(same_device(adapter, other_adapter));  // ttyUSB0 is someone else now
  const DeviceIdentity no_serial{makedev(188, 0), "1a86:7523", false};
  EXPECT_TRUE(same_device(no_serial, no_serial));
  EXPECT_FALSE(same_device(no_serial, DeviceIdentity{makedev(188, 0), "067b:2303", false}));
  EXPECT_FALSE(same_device(no_serial, DeviceIdentity{makedev(188, 1), "1a86:7523", false}));
  const DeviceIdentity pts4{makedev(136, 4), "", false};
  EXPECT_TRUE(same_device(pts4, pts4));
  EXPECT_FALSE(same_device(pts4, DeviceIdentity{makedev(136, 5), "", false}));
}

}  // namespace
}  // namespace quatd::drivers::serial
