// SPDX-License-Identifier: MIT
// The table of serial protocols: adding a protocol is one file and one row here.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "quatd/drivers/protocols/protocol.hpp"

namespace quatd::drivers::protocols {

struct ProtocolInfo {
  std::string_view name;         ///< as in `protocol=` and `--protocol`
  std::string_view description;  ///< one line for help texts
  bool has_device_time;          ///< frames carry the device clock (else: arrival timing)
  std::unique_ptr<Parser> (*make_parser)(const ProtocolOptions&);
  std::unique_ptr<Encoder> (*make_encoder)(const ProtocolOptions&);
};

/// Every protocol, in a stable order.
std::span<const ProtocolInfo> protocol_table() noexcept;
/// The row named `name`, or nullptr.
const ProtocolInfo* find_protocol(std::string_view name) noexcept;
/// "witmotion|imuf|csv", for messages and help.
std::string protocol_names();

}  // namespace quatd::drivers::protocols
