// SPDX-License-Identifier: MIT
// Register models of the InvenSense MPU-6050 / MPU-6500 / MPU-9250 and of the AK8963
// magnetometer inside the MPU-9250 (reachable only through the I2C bypass).
#pragma once

#include <cstdint>
#include <memory>

#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim {

enum class MpuVariant { kMpu6050, kMpu6500, kMpu9250 };

class Mpu6xxxModel;

/// AK8963 at 0x0C: WIA, fuse-ROM ASA, continuous 8/100 Hz modes, ST1.DRDY / ST2 release.
class Ak8963Model final : public RegisterModel {
 public:
  Ak8963Model(const drivers::Clock& clock, SampleFeed feed, const Mpu6xxxModel& host,
              ModelParams params = {});
  /// Sensitivity adjustment values (fuse ROM); defaults 0xB0, 0xB4, 0xA8 (adjust 1.16..1.19).
  std::uint8_t asa[3] = {0xB0, 0xB4, 0xA8};

 protected:
  [[nodiscard]] std::array<std::uint8_t, 256> reset_values() const override;
  [[nodiscard]] std::uint8_t who_am_i_register() const override { return 0x00; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  void fifo_frame(const drivers::Sample&, std::vector<std::uint8_t>&) override {}
  void latch_data_registers(const drivers::Sample& s) override;
  [[nodiscard]] bool data_ready_enabled() const override { return false; }
  std::optional<std::uint8_t> on_read(std::uint8_t reg) override;
  void on_write(std::uint8_t reg, std::uint8_t value) override;
  [[nodiscard]] bool reachable() const override;

 private:
  const Mpu6xxxModel& host_;
};

class Mpu6xxxModel final : public RegisterModel {
 public:
  /// `mag_feed` gives the AK8963 its field (MPU-9250 only); empty = `feed`. A separate feed
  /// lets a caller whose feed advances a generator keep the magnetometer's reads, which come at
  /// their own times, from advancing it.
  Mpu6xxxModel(MpuVariant variant, const drivers::Clock& clock, SampleFeed feed,
               ModelParams params = {}, SampleFeed mag_feed = {});
  ~Mpu6xxxModel() override;

  [[nodiscard]] MpuVariant variant() const noexcept { return variant_; }
  /// The AK8963 die (MPU-9250 only; attach it to the adapter at 0x0C), else nullptr.
  [[nodiscard]] Ak8963Model* magnetometer() noexcept { return mag_.get(); }
  /// INT_PIN_CFG.BYPASS_EN set and USER_CTRL.I2C_MST_EN clear.
  [[nodiscard]] bool bypass_enabled() const noexcept;

 protected:
  [[nodiscard]] std::array<std::uint8_t, 256> reset_values() const override;
  [[nodiscard]] std::uint8_t who_am_i_register() const override { return 0x75; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  [[nodiscard]] std::size_t fifo_capacity() const override;
  [[nodiscard]] bool fifo_stop_on_full() const override;
  void fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) override;
  [[nodiscard]] std::optional<std::uint8_t> fifo_data_register() const override { return 0x74; }
  void latch_data_registers(const drivers::Sample& s) override;
  [[nodiscard]] bool data_ready_enabled() const override;
  std::optional<std::uint8_t> on_read(std::uint8_t reg) override;
  void on_write(std::uint8_t reg, std::uint8_t value) override;
  void on_fifo_overflow() override;

 private:
  void encode(const drivers::Sample& s, std::uint8_t* accel_temp_gyro) const;
  MpuVariant variant_;
  std::unique_ptr<Ak8963Model> mag_;
};

}  // namespace quatd::sim
