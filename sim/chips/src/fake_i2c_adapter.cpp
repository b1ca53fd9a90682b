// SPDX-License-Identifier: MIT
// Devices forward to the model at their address, looked up per transfer so a model attached
// later (or an empty address) behaves like a chip that appears or NAKs.
#include "quatd/sim/chips/fake_i2c_adapter.hpp"

#include <fmt/format.h>

namespace quatd::sim {
namespace {

class ModelDevice final : public drivers::RegisterBus {
 public:
  ModelDevice(const std::map<std::uint8_t, RegisterModel*>& models, std::string name,
              std::uint8_t address)
      : models_(models), name_(std::move(name)), address_(address) {}

  drivers::Result<void> read(std::uint8_t reg, std::span<std::uint8_t> out) override {
    auto* m = model();
    if (!m) return drivers::error(std::errc::no_such_device_or_address);
    return m->read(reg, out);
  }
  drivers::Result<void> write(std::uint8_t reg, std::span<const std::uint8_t> data) override {
    auto* m = model();
    if (!m) return drivers::error(std::errc::no_such_device_or_address);
    return m->write(reg, data);
  }
  [[nodiscard]] std::string describe() const override {
    return fmt::format("{}@0x{:02X}", name_, address_);
  }

 private:
  RegisterModel* model() const {
    const auto it = models_.find(address_);
    return it == models_.end() ? nullptr : it->second;
  }
  const std::map<std::uint8_t, RegisterModel*>& models_;
  std::string name_;
  std::uint8_t address_;
};

}  // namespace

drivers::Result<std::unique_ptr<drivers::RegisterBus>> FakeI2cAdapter::device(
    std::uint8_t address) {
  if (address > 0x7F) return drivers::error(std::errc::invalid_argument);
  return std::unique_ptr<drivers::RegisterBus>(
      std::make_unique<ModelDevice>(models_, name_, address));
}

}  // namespace quatd::sim
