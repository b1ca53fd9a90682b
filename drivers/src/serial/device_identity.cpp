// SPDX-License-Identifier: MIT
// Sysfs: /sys/dev/char/MAJ:MIN links to the tty's device directory; the USB device is the
// nearest parent directory with idVendor/idProduct (and `serial` when the device reports an
// iSerial string). Procfs: field 7 of /proc/PID/stat is the controlling terminal's device
// number, major in bits 15..8, minor in bits 31..20 and 7..0 (proc(5)).
#include "quatd/drivers/serial/device_identity.hpp"

#include <dirent.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <fmt/format.h>

namespace quatd::drivers::serial {
namespace {

std::string first_line(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r'))
    line.pop_back();
  return line;
}

void find_usb_device(DeviceIdentity& id, const std::string& sysfs) {
  std::error_code ec;
  const std::filesystem::path link =
      fmt::format("{}/dev/char/{}:{}", sysfs, major(id.rdev), minor(id.rdev));
  std::filesystem::path dir = std::filesystem::canonical(link, ec);
  if (ec) return;
  const std::filesystem::path root = std::filesystem::canonical(sysfs, ec);
  if (ec) return;
  for (; dir != root && dir.has_relative_path() && dir != dir.parent_path();
       dir = dir.parent_path()) {
    if (!std::filesystem::exists(dir / "idVendor", ec)) continue;
    id.usb = fmt::format("{}:{}", first_line(dir / "idVendor"), first_line(dir / "idProduct"));
    if (const std::string serial = first_line(dir / "serial"); !serial.empty()) {
      id.usb += " " + serial;
      id.usb_has_serial = true;
    }
    return;
  }
}

// proc(5): the device number of the controlling terminal, as the kernel's new_encode_dev().
dev_t decode_tty_nr(std::uint32_t nr) {
  return makedev(static_cast<unsigned>((nr >> 8) & 0xfff),
                 static_cast<unsigned>((nr & 0xff) | ((nr >> 12) & 0xfff00)));
}

}  // namespace

std::string DeviceIdentity::describe() const {
  std::string s = fmt::format("{}:{}", major(rdev), minor(rdev));
  if (!usb.empty()) s += fmt::format(" (USB {})", usb);
  return s;
}

std::optional<DeviceIdentity> identify_device(int fd, const std::string& sysfs) {
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISCHR(st.st_mode)) return std::nullopt;
  DeviceIdentity id;
  id.rdev = st.st_rdev;
  find_usb_device(id, sysfs);
  return id;
}

bool same_device(const DeviceIdentity& first, const DeviceIdentity& now) {
  if (first.usb_has_serial) return now.usb == first.usb;
  return now.rdev == first.rdev && now.usb == first.usb;
}

std::optional<pid_t> controlling_process(dev_t rdev, const std::string& proc) {
  const std::unique_ptr<DIR, int (*)(DIR*)> dir(::opendir(proc.c_str()), &::closedir);
  if (!dir) return std::nullopt;
  while (const dirent* e = ::readdir(dir.get())) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (pid <= 0 || *end != '\0') continue;
    const std::string stat = first_line(fmt::format("{}/{}/stat", proc, e->d_name));
    // The command name (field 2) may hold blanks and parentheses: count from the last ')'.
    const auto paren = stat.rfind(')');
    if (paren == std::string::npos) continue;
    std::istringstream fields(stat.substr(paren + 1));
    std::string state;
    long ppid = 0, pgrp = 0, session = 0;
    long long tty_nr = 0;  // printed as a signed int
    if (!(fields >> state >> ppid >> pgrp >> session >> tty_nr)) continue;
    if (tty_nr != 0 && decode_tty_nr(static_cast<std::uint32_t>(tty_nr)) == rdev)
      return static_cast<pid_t>(pid);
  }
  return std::nullopt;
}

}  // namespace quatd::drivers::serial
