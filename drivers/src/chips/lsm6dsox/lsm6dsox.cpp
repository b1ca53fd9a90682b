// SPDX-License-Identifier: MIT
// LSM6DSOX driver. The tagged FIFO interleaves gyro and accel words at the same batch rate; a
// sample is emitted when one of each has arrived, in either order. A second word of the same
// kind before its partner means a word was lost: the older one is dropped and counted. Overflow
// (FIFO_OVR_IA, or a count near the 3 KiB size) resets the FIFO through bypass mode, as the
// kernel does (drivers.md §1.6).
#include "quatd/drivers/chips/lsm6dsox/lsm6dsox.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "quatd/drivers/i2c/option_choice.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::chips {

using namespace lsm6dsox;

namespace {

constexpr double kG = 9.80665;
constexpr std::int64_t kTempPeriodNs = 100'000'000;
constexpr int kAccelFs[4] = {2, 4, 8, 16};
constexpr std::uint8_t kAccelFsCode[4] = {0, 2, 3, 1};  // CTRL1_XL FS_XL for ±2, 4, 8, 16 g
constexpr int kGyroFs[5] = {125, 250, 500, 1000, 2000};

static_assert(lsm6dsox_configuration(Lsm6dsoxSettings{}).find(reg::CTRL3_C)->set & CTRL3_C_IF_INC);

std::int16_t le16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[1] << 8 | p[0]));
}

}  // namespace

Lsm6dsoxSettings lsm6dsox_settings(const i2c::ChipOptions& o) {
  Lsm6dsoxSettings s;
  s.accel_fs =
      kAccelFsCode[i2c::choose_option(kAccelFs, o.accel_range_g, "accel_range", "LSM6DSOX")];
  s.gyro_index = i2c::choose_option(kGyroFs, o.gyro_range_dps, "gyro_range", "LSM6DSOX");
  const double rates[10] = {12.5, 26, 52, 104, 208, 416, 833, 1666, 3332, 6667};
  s.odr_code =
      static_cast<std::uint8_t>(i2c::choose_option(rates, o.rate_hz, "rate", "LSM6DSOX") + 1);
  s.rate_hz = ODR_HZ[s.odr_code];
  if (o.lpf_hz > 0) {
    throw UriError(fmt::format(
        "option lpf={} is not supported by the LSM6DSOX driver yet (the default filter is "
        "used)",
        o.lpf_hz));
  }
  s.data_ready = o.data_ready;
  return s;
}

Lsm6dsox::Lsm6dsox(std::unique_ptr<RegisterBus> bus, const i2c::ChipOptions& options,
                   std::shared_ptr<spdlog::logger> logger)
    : ChipDriver(std::move(bus), std::move(logger)),
      settings_(lsm6dsox_settings(options)),
      table_(lsm6dsox_configuration(settings_)) {
  gyro_scale_ = GYRO_MDPS_PER_LSB[settings_.gyro_index] * 1e-3 * std::numbers::pi / 180.0;
  accel_scale_ = ACCEL_MG_PER_LSB[settings_.accel_fs] * 1e-3 * kG;
}

std::int64_t Lsm6dsox::nominal_period_ns() const {
  return std::llround(1e9 / settings_.rate_hz);
}

void Lsm6dsox::extra_counters(std::vector<Counter>& out) const {
  out.push_back({"unpaired_words", unpaired_words_});
}

Result<void> Lsm6dsox::start_reset() {
  return bus_.write_u8(reg::CTRL3_C, CTRL3_C_SW_RESET | CTRL3_C_IF_INC);
}

std::int64_t Lsm6dsox::reset_wait_ns() const {
  return RESET_WAIT_NS;
}

Result<bool> Lsm6dsox::reset_complete() {
  auto id = check_identity(reg::WHO_AM_I, WHO_AM_I_VALUE);
  if (!id || !*id) return id;
  auto c3 = bus_.read_u8(reg::CTRL3_C);
  if (!c3) return tl::unexpected(c3.error());
  return (*c3 & CTRL3_C_SW_RESET) == 0;
}

std::span<const i2c::RegisterSetting> Lsm6dsox::configuration() const {
  return table_.view();
}

Result<void> Lsm6dsox::discard_fifo() {
  mark_gap();
  pending_gyro_.reset();
  pending_accel_.reset();
  if (auto r = bus_.write_u8(reg::FIFO_CTRL4, FIFO_MODE_BYPASS); !r) return r;
  return bus_.write_u8(reg::FIFO_CTRL4, FIFO_MODE_CONTINUOUS);
}

Result<std::int64_t> Lsm6dsox::start_streaming(std::int64_t now_ns) {
  next_temp_ns_ = now_ns;
  if (auto r = discard_fifo(); !r) return tl::unexpected(r.error());
  // Gyro turn-on: ~70 ms (datasheet ◐); the kernel discards the first samples too.
  return 70'000'000;
}

Result<void> Lsm6dsox::read_fifo(std::int64_t now_ns, std::vector<Sample>& out) {
  if (now_ns >= next_temp_ns_) {
    std::uint8_t t[2];
    if (auto r = bus_.read(reg::OUT_TEMP_L, t); !r) return r;
    temp_c_ = le16(t) / TEMP_SENSITIVITY + TEMP_OFFSET;
    next_temp_ns_ = now_ns + kTempPeriodNs;
  }
  std::uint8_t st[2];
  if (auto r = bus_.read(reg::FIFO_STATUS1, st); !r) return r;
  const std::size_t words = static_cast<std::size_t>((st[1] & FIFO_STATUS2_DIFF_MASK) << 8 | st[0]);
  if ((st[1] & (FIFO_STATUS2_FIFO_OVR_IA | FIFO_STATUS2_OVER_RUN_LATCHED)) ||
      (words + 2) * FIFO_WORD_BYTES > FIFO_SIZE_BYTES) {
    count_fifo_overflow();
    logger_->warn("{} on {}: FIFO overrun ({} words); resetting the FIFO", part(), bus_.describe(),
                  words);
    return discard_fifo();
  }
  if (words == 0) {
    count_fifo_empty();
    return {};
  }
  buf_.resize(words * FIFO_WORD_BYTES);
  if (auto r = bus_.read(reg::FIFO_DATA_OUT_TAG, buf_); !r) return r;
  for (std::size_t w = 0; w < words; ++w) {
    const std::uint8_t* p = buf_.data() + w * FIFO_WORD_BYTES;
    const std::uint8_t tag = p[0] >> 3;
    const fusion::Vec3 v{static_cast<double>(le16(p + 1)), static_cast<double>(le16(p + 3)),
                         static_cast<double>(le16(p + 5))};
    auto& slot = tag == TAG_GYRO_NC ? pending_gyro_ : pending_accel_;
    if (tag != TAG_GYRO_NC && tag != TAG_ACCEL_NC) continue;  // temperature, timestamp, hub
    if (slot) ++unpaired_words_;
    slot = v;
    if (pending_gyro_ && pending_accel_) {
      Sample s;
      s.gyro = *pending_gyro_ * gyro_scale_;
      s.accel = *pending_accel_ * accel_scale_;
      s.temp_c = temp_c_;
      for (const double c : {pending_gyro_->x, pending_gyro_->y, pending_gyro_->z,
                             pending_accel_->x, pending_accel_->y, pending_accel_->z}) {
        if (c >= 32767.0 || c <= -32768.0) s.flags |= kSampleSaturated;
      }
      pending_gyro_.reset();
      pending_accel_.reset();
      emit(s, out);
    }
  }
  return {};
}

}  // namespace quatd::drivers::chips
