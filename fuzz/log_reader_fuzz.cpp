// SPDX-License-Identifier: MIT
// Fuzzes the log reader and the typed row view: any bytes must give rows or a FormatError,
// never a crash, a hang or a sanitizer report.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = memfd_create("log", MFD_CLOEXEC);
  if (fd < 0) return 0;
  if (write(fd, data, size) != static_cast<ssize_t>(size)) {
    close(fd);
    return 0;
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  try {
    quatd::recording::Reader r(path);
    const quatd::recording::ImuColumns cols(r.header(), r.path());
    while (const auto* row = r.next()) {
      const auto rec = cols.record(*row);
      (void)rec;
    }
  } catch (const quatd::recording::FormatError&) {
  }
  close(fd);
  return 0;
}
