// SPDX-License-Identifier: MIT
// IMU CSV lines: the plain-text convention for microcontrollers that print their readings
// (docs/drivers.md "CSV lines"): `t_us,ax,ay,az,gx,gy,gz[,mx,my,mz][,temp][*hh]\n` in SI
// units, `#` comment lines, optional NMEA-style XOR checksum.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>

#include "quatd/drivers/protocols/protocol.hpp"

namespace quatd::drivers::protocols::imu_csv {

/// Longest accepted line including its terminator, bytes; longer lines are length errors.
constexpr std::size_t kMaxLine = 256;

/// XOR of all bytes of `text` (the part of a line before '*').
std::uint8_t checksum(std::string_view text) noexcept;

/// Parser: one sample per data line. Field counts 7 (no mag, no temp), 8 (temp), 10 (mag) and
/// 11 (mag and temp) are accepted; anything else is a syntax error. `# … rate_hz=X …` comment
/// lines announce the rate. Counters: syntax_errors, bad_checksum, length_errors, comments.
std::unique_ptr<Parser> make_parser(const ProtocolOptions& options);
/// Encoder: 9 significant digits per value (below float resolution loss for any IMU), with a
/// checksum; describe() is the `# imu-csv v1 …` comment line.
std::unique_ptr<Encoder> make_encoder(const ProtocolOptions& options);

}  // namespace quatd::drivers::protocols::imu_csv
