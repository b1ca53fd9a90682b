// SPDX-License-Identifier: MIT
// BMI160 driver. Headerless FIFO frames carry no marker, so alignment rests on reading whole
// frames: a byte count that is not a multiple of 12, or one that reaches the FIFO size (the FIFO
// then overwrites its oldest bytes), means lost or misaligned data and a flush (ArduPilot
// flushes on backlog too, docs/driver-sources.md §1.7).
#include "quatd/drivers/chips/bmi160/bmi160.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "quatd/drivers/i2c/option_choice.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::chips {

using namespace bmi160;

namespace {

constexpr double kG = 9.80665;
constexpr std::int64_t kTempPeriodNs = 100'000'000;
// ACC_RANGE codes for ±2/4/8/16 g and GYR_RANGE codes 0..4 for ±2000..125 dps (LNX-BMI160 ✔).
constexpr int kAccelFs[4] = {2, 4, 8, 16};
constexpr std::uint8_t kAccelRangeCode[4] = {0x03, 0x05, 0x08, 0x0C};
constexpr int kGyroFs[5] = {2000, 1000, 500, 250, 125};

static_assert(bmi160_configuration(Bmi160Settings{}).find(reg::FIFO_CONFIG_1)->clear &
              FIFO_CONFIG_1_HEADER_EN);

std::int16_t le16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[1] << 8 | p[0]));
}

}  // namespace

Bmi160Settings bmi160_settings(const i2c::ChipOptions& o) {
  Bmi160Settings s;
  const std::uint8_t a = i2c::choose_option(kAccelFs, o.accel_range_g, "accel_range", "BMI160");
  s.acc_range = kAccelRangeCode[a];
  s.accel_fs_g = kAccelFs[a];
  s.gyr_range = i2c::choose_option(kGyroFs, o.gyro_range_dps, "gyro_range", "BMI160");
  s.gyro_fs_dps = kGyroFs[s.gyr_range];
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : 800.0;
  bool found = false;
  for (std::uint8_t c = ODR_CODE_MIN; c <= ODR_CODE_MAX; ++c) {
    const double hz = 100.0 * std::pow(2.0, c - 8);
    if (std::abs(hz - rate) < 1e-6) {
      s.odr_code = c;
      s.rate_hz = hz;
      found = true;
    }
  }
  if (!found) {
    throw UriError(fmt::format(
        "option rate={} is not a BMI160 output rate (25, 50, 100, 200, 400, 800, 1600)", rate));
  }
  if (o.lpf_hz > 0) {
    // Normal mode's 3 dB bandwidth is about ODR·0.4; OSR2 and OSR4 halve it each time (BMI160
    // datasheet §2.4.1/2.4.2 ◐: the gyro's figures are close to, not exactly, these). Codes for
    // normal, OSR2, OSR4 are 2, 1, 0 in both acc_bwp and gyr_bwp (Bosch BMI160_SensorAPI
    // bmi160_defs.h BMI160_ACCEL_BW_{OSR4_AVG1,OSR2_AVG2,NORMAL_AVG4}, BMI160_GYRO_BW_*_MODE ✔).
    const double bw[3] = {s.rate_hz * 0.4, s.rate_hz * 0.2, s.rate_hz * 0.1};
    int k = 0;
    while (k < 3 && bw[k] > o.lpf_hz)
      ++k;
    if (k == 3) {
      throw UriError(fmt::format(
          "option lpf={} is not supported by the BMI160 at rate={} ({}, {}, {} Hz, or 0)", o.lpf_hz,
          s.rate_hz, bw[0], bw[1], bw[2]));
    }
    s.acc_bwp = static_cast<std::uint8_t>(2 - k);
    s.gyr_bwp = s.acc_bwp;
  }
  s.data_ready = o.data_ready;
  return s;
}

Bmi160::Bmi160(std::unique_ptr<RegisterBus> bus, const i2c::ChipOptions& options,
               std::shared_ptr<spdlog::logger> logger)
    : ChipDriver(std::move(bus), std::move(logger)),
      settings_(bmi160_settings(options)),
      table_(bmi160_configuration(settings_)) {
  // Full scale / 32768 per LSB: matches the kernel's 1065 µrad/s and 598 µm/s² (LNX-BMI160 ✔).
  gyro_scale_ = settings_.gyro_fs_dps / 32768.0 * std::numbers::pi / 180.0;
  accel_scale_ = settings_.accel_fs_g / 32768.0 * kG;
}

std::int64_t Bmi160::nominal_period_ns() const {
  return std::llround(1e9 / settings_.rate_hz);
}

Result<void> Bmi160::start_reset() {
  power_step_ = 0;
  return bus_.write_u8(reg::CMD, CMD_SOFTRESET);
}

std::int64_t Bmi160::reset_wait_ns() const {
  return RESET_WAIT_NS;
}

Result<bool> Bmi160::reset_complete() {
  auto id = check_identity(reg::CHIP_ID, CHIP_ID_VALUE);
  if (!id || !*id) return id;
  // One command per call: the state machine polls every 10 ms, longer than the accelerometer's
  // 3.8 ms; the gyro's 80 ms start is waited for through PMU_STATUS.
  if (power_step_ == 0) {
    if (auto r = bus_.write_u8(reg::CMD, CMD_ACC_NORMAL); !r) return tl::unexpected(r.error());
    power_step_ = 1;
    return false;
  }
  if (power_step_ == 1) {
    if (auto r = bus_.write_u8(reg::CMD, CMD_GYR_NORMAL); !r) return tl::unexpected(r.error());
    power_step_ = 2;
    return false;
  }
  auto pmu = bus_.read_u8(reg::PMU_STATUS);
  if (!pmu) return tl::unexpected(pmu.error());
  return (*pmu & PMU_STATUS_ACC_MASK) == PMU_STATUS_ACC_NORMAL &&
         (*pmu & PMU_STATUS_GYR_MASK) == PMU_STATUS_GYR_NORMAL;
}

std::span<const i2c::RegisterSetting> Bmi160::configuration() const {
  return table_.view();
}

Result<void> Bmi160::discard_fifo() {
  mark_gap();
  return bus_.write_u8(reg::CMD, CMD_FIFO_FLUSH);
}

Result<std::int64_t> Bmi160::start_streaming(std::int64_t now_ns) {
  next_temp_ns_ = now_ns;
  if (auto r = discard_fifo(); !r) return tl::unexpected(r.error());
  // The filters settle within a few samples; the gyro start was already waited for.
  return 4 * nominal_period_ns();
}

Result<void> Bmi160::read_fifo(std::int64_t now_ns, std::vector<Sample>& out) {
  if (now_ns >= next_temp_ns_) {
    std::uint8_t t[2];
    if (auto r = bus_.read(reg::TEMPERATURE_0, t); !r) return r;
    temp_c_ = le16(t) / TEMP_SENSITIVITY + TEMP_OFFSET;
    next_temp_ns_ = now_ns + kTempPeriodNs;
  }
  std::uint8_t c[2];
  if (auto r = bus_.read(reg::FIFO_LENGTH_0, c); !r) return r;
  const std::size_t count = static_cast<std::size_t>((c[1] & 0x07) << 8 | c[0]);
  if (count + FIFO_FRAME_BYTES > FIFO_SIZE || count % FIFO_FRAME_BYTES != 0) {
    count_fifo_overflow();
    logger_->warn("{} on {}: FIFO overflow ({} bytes); flushing", part(), bus_.describe(), count);
    return discard_fifo();
  }
  const std::size_t frames = count / FIFO_FRAME_BYTES;
  if (frames == 0) {
    count_fifo_empty();
    return {};
  }
  buf_.resize(frames * FIFO_FRAME_BYTES);
  if (auto r = bus_.read(reg::FIFO_DATA, buf_); !r) return r;
  for (std::size_t f = 0; f < frames; ++f) {
    const std::uint8_t* p = buf_.data() + f * FIFO_FRAME_BYTES;
    Sample s;
    s.gyro = {le16(p) * gyro_scale_, le16(p + 2) * gyro_scale_, le16(p + 4) * gyro_scale_};
    s.accel = {le16(p + 6) * accel_scale_, le16(p + 8) * accel_scale_, le16(p + 10) * accel_scale_};
    s.temp_c = temp_c_;
    for (int k = 0; k < 6; ++k) {
      const std::int16_t v = le16(p + 2 * k);
      if (v == INT16_MAX || v == INT16_MIN) s.flags |= kSampleSaturated;
    }
    emit(s, out);
  }
  return {};
}

}  // namespace quatd::drivers::chips
