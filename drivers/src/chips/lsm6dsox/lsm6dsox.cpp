// SPDX-License-Identifier: MIT
// LSM6DSOX driver. The tagged FIFO interleaves gyro and accel words at the same batch rate; a
// sample is emitted when one of each has arrived, in either order. A second word of the same
// kind before its partner means a word was lost: the older one is dropped and counted. Overflow
// (FIFO_OVR_IA, or a count near the 3 KiB size) resets the FIFO through bypass mode, as the
// kernel does (docs/driver-sources.md §1.6).
#include "quatd/drivers/chips/lsm6dsox/lsm6dsox.hpp"

#include <array>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::chips {

using namespace lsm6dsox;

namespace {

static_assert(lsm6dsox_configuration(Lsm6dsoxSettings{}).find(reg::CTRL3_C)->set & CTRL3_C_IF_INC);

}  // namespace

Lsm6dsoxSettings lsm6dsox_settings(const i2c::ChipOptions& o) {
  Lsm6dsoxSettings s;
  s.ranges = st_lsm6dsx::choose_ranges(o, "LSM6DSOX");
  s.odr_code = st_lsm6dsx::choose_odr_code(o.rate_hz > 0.0 ? o.rate_hz : 833.0, 10, "LSM6DSOX");
  s.rate_hz = ODR_HZ[s.odr_code];
  if (o.lpf_hz > 0) {
    std::uint8_t c = 0;
    while (c < 8 && s.rate_hz / LPF2_XL_DIVISOR[c] > o.lpf_hz)
      ++c;
    if (c == 8) {
      std::string list;
      for (const double d : LPF2_XL_DIVISOR)
        list += fmt::format("{}{}", list.empty() ? "" : ", ", s.rate_hz / d);
      throw UriError(
          fmt::format("option lpf={} is not supported by the LSM6DSOX at rate={} ({} "
                      "Hz, or 0)",
                      o.lpf_hz, s.rate_hz, list));
    }
    s.accel_lpf2 = true;
    s.hpcf_xl = c;
  }
  s.data_ready = o.data_ready;
  return s;
}

Lsm6dsox::Lsm6dsox(std::unique_ptr<RegisterBus> bus, const i2c::ChipOptions& options,
                   std::shared_ptr<spdlog::logger> logger)
    : Lsm6dsxDriver(std::move(bus), std::move(logger), WHO_AM_I_VALUE, TEMP_SENSITIVITY),
      settings_(lsm6dsox_settings(options)),
      table_(lsm6dsox_configuration(settings_)),
      convert_(settings_.ranges) {}

std::int64_t Lsm6dsox::nominal_period_ns() const {
  return std::llround(1e9 / settings_.rate_hz);
}

void Lsm6dsox::extra_counters(std::vector<Counter>& out) const {
  out.push_back({"unpaired_words", unpaired_words_});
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
  restart_temperature(now_ns);
  if (auto r = discard_fifo(); !r) return tl::unexpected(r.error());
  // Gyro turn-on: ~70 ms (datasheet ◐); the kernel discards the first samples too.
  return 70'000'000;
}

Result<void> Lsm6dsox::read_fifo(std::int64_t now_ns, std::vector<Sample>& out) {
  if (auto r = update_temperature(now_ns); !r) return r;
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
    const std::array<std::int16_t, 3> v{le16(p + 1), le16(p + 3), le16(p + 5)};
    auto& slot = tag == TAG_GYRO_NC ? pending_gyro_ : pending_accel_;
    if (tag != TAG_GYRO_NC && tag != TAG_ACCEL_NC) continue;  // temperature, timestamp, hub
    if (slot) ++unpaired_words_;
    slot = v;
    if (pending_gyro_ && pending_accel_) {
      const auto& g = *pending_gyro_;
      const auto& a = *pending_accel_;
      Sample s = convert_.sample({g[0], g[1], g[2], a[0], a[1], a[2]});
      s.temp_c = temperature_c();
      pending_gyro_.reset();
      pending_accel_.reset();
      emit(s, out);
    }
  }
  return {};
}

}  // namespace quatd::drivers::chips
