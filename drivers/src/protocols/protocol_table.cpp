// SPDX-License-Identifier: MIT
#include "quatd/drivers/protocols/protocol_table.hpp"

#include <array>

#include "quatd/drivers/protocols/imu_csv.hpp"
#include "quatd/drivers/protocols/imuf.hpp"
#include "quatd/drivers/protocols/witmotion.hpp"

namespace quatd::drivers::protocols {
namespace {

constexpr std::array kProtocols{
    ProtocolInfo{"witmotion", "WitMotion standard 0x55 frames (WT901, JY901, HWT905)", false,
                 &witmotion::make_parser, &witmotion::make_encoder},
    ProtocolInfo{"imuf", "IMUF, quatd's framed binary protocol (docs/imuf.md)", true,
                 &imuf::make_parser, &imuf::make_encoder},
    ProtocolInfo{"csv", "IMU CSV text lines t_us,ax,ay,az,gx,gy,gz[,mx,my,mz][,temp]", true,
                 &imu_csv::make_parser, &imu_csv::make_encoder},
};

}  // namespace

std::span<const ProtocolInfo> protocol_table() noexcept {
  return kProtocols;
}

const ProtocolInfo* find_protocol(std::string_view name) noexcept {
  for (const auto& p : kProtocols) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::string protocol_names() {
  std::string s;
  for (const auto& p : kProtocols) {
    if (!s.empty()) s += '|';
    s += p.name;
  }
  return s;
}

}  // namespace quatd::drivers::protocols
