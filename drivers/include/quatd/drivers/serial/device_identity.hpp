// SPDX-License-Identifier: MIT
// DeviceIdentity: what a serial path named when it was first opened, so that a reopen after a
// hang-up takes the same device or none, and never a terminal someone is using.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>

namespace quatd::drivers::serial {

struct DeviceIdentity {
  dev_t rdev = 0;  ///< major/minor of the character device
  /// The USB device behind it, from sysfs: "VID:PID" and, when the device has one, " SERIAL"
  /// (its iSerial string, what /dev/serial/by-id names carry). Empty when not USB.
  std::string usb;
  bool usb_has_serial = false;

  /// "188:0 (USB 0403:6001 A10K2Q3R)", "136:4".
  [[nodiscard]] std::string describe() const;
};

/// The identity of the character device open on `fd`; nullopt when it is not one. `sysfs` is
/// the root of sysfs (tests give a fake tree).
std::optional<DeviceIdentity> identify_device(int fd, const std::string& sysfs = "/sys");

/// Whether `now` is the device that was `first`. With a USB serial number the serial decides,
/// since an adapter that is unplugged and plugged in again may come back under another name
/// (ttyUSB0 → ttyUSB1, which a /dev/serial/by-id link follows); without one, the major/minor
/// must be the same (and the USB vendor:product, where there is one).
bool same_device(const DeviceIdentity& first, const DeviceIdentity& now);

/// A process whose controlling terminal is the character device `rdev` (from /proc/PID/stat,
/// `tty_nr`), or nullopt. A terminal that is someone's controlling terminal is a session — a
/// shell, a login — and must never be taken over. `proc` is the root of procfs. Processes
/// hidden from this one (hidepid, a sandbox's ProtectProc=) are not seen.
std::optional<pid_t> controlling_process(dev_t rdev, const std::string& proc = "/proc");

}  // namespace quatd::drivers::serial
