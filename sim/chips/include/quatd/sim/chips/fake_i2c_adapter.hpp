// SPDX-License-Identifier: MIT
// FakeI2cAdapter: an I2cAdapter whose addresses are served by register models (not owned).
// Like i2c-dev, device() never touches the bus; transfers to an empty address fail with ENXIO.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "quatd/drivers/register_bus.hpp"
#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim {

class FakeI2cAdapter final : public drivers::I2cAdapter {
 public:
  explicit FakeI2cAdapter(std::string name = "/dev/i2c-fake") : name_(std::move(name)) {}
  /// `model` must outlive the adapter and every device handed out.
  void attach(std::uint8_t address, RegisterModel& model) { models_[address] = &model; }

  drivers::Result<std::unique_ptr<drivers::RegisterBus>> device(std::uint8_t address) override;
  [[nodiscard]] std::string describe() const override { return name_; }

 private:
  std::string name_;
  std::map<std::uint8_t, RegisterModel*> models_;
};

}  // namespace quatd::sim
