// SPDX-License-Identifier: MIT
// LSM6DS3 / LSM6DSL driver. The FIFO has no tags: words come in a fixed pattern (gyro x, y, z,
// accel x, y, z) and FIFO_STATUS3/4 say which pattern word is read next. The driver keeps the
// words of an unfinished pattern between reads; when the chip's pattern index disagrees with
// that count (words were overwritten in continuous mode, or a read was lost) it drops words up
// to the next pattern start and counts them, so gyro and accel are never mixed up. Overflow
// (OVER_RUN, or a count near the capacity) resets the FIFO through bypass mode, as the kernel
// does (docs/driver-sources.md §1.6).
#include "quatd/drivers/chips/lsm6ds3/lsm6ds3.hpp"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include <spdlog/spdlog.h>

#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::chips {

using namespace lsm6ds3;

namespace {

static_assert(lsm6ds3_configuration(Lsm6ds3Settings{}).find(reg::CTRL3_C)->set & CTRL3_C_IF_INC);

}  // namespace

Lsm6ds3Settings lsm6ds3_settings(const i2c::ChipOptions& o, const Variant& v) {
  Lsm6ds3Settings s;
  s.ranges = st_lsm6dsx::choose_ranges(o, v.part);
  s.odr_code =
      st_lsm6dsx::choose_odr_code(o.rate_hz > 0.0 ? o.rate_hz : 833.0, v.max_odr_code, v.part);
  s.rate_hz = st_lsm6dsx::ODR_HZ[s.odr_code];
  if (o.lpf_hz > 0) {
    bool found = false;
    for (const auto& c : LPF2_XL_CHOICES) {
      if (s.rate_hz / c.divisor <= o.lpf_hz) {
        s.accel_lpf2 = true;
        s.hpcf_xl = c.code;
        found = true;
        break;
      }
    }
    if (!found) {
      std::string list;
      for (const auto& c : LPF2_XL_CHOICES)
        list += fmt::format("{}{}", list.empty() ? "" : ", ", s.rate_hz / c.divisor);
      throw UriError(
          fmt::format("option lpf={} is not supported by the {} at rate={} ({} Hz, or 0)", o.lpf_hz,
                      v.part, s.rate_hz, list));
    }
  }
  s.data_ready = o.data_ready;
  return s;
}

Lsm6ds3::Lsm6ds3(std::unique_ptr<RegisterBus> bus, const Variant& variant,
                 const i2c::ChipOptions& options, std::shared_ptr<spdlog::logger> logger)
    : Lsm6dsxDriver(std::move(bus), std::move(logger), variant.who_am_i, variant.temp_lsb_per_c),
      variant_(variant),
      settings_(lsm6ds3_settings(options, variant)),
      table_(lsm6ds3_configuration(settings_)),
      convert_(settings_.ranges) {}

std::int64_t Lsm6ds3::nominal_period_ns() const {
  return std::llround(1e9 / settings_.rate_hz);
}

void Lsm6ds3::extra_counters(std::vector<Counter>& out) const {
  out.push_back({"pattern_skipped_words", skipped_words_});
}

std::span<const i2c::RegisterSetting> Lsm6ds3::configuration() const {
  return table_.view();
}

Result<void> Lsm6ds3::discard_fifo() {
  mark_gap();
  set_words_ = 0;
  const std::uint8_t odr = static_cast<std::uint8_t>(settings_.odr_code << FIFO_CTRL5_ODR_SHIFT);
  if (auto r = bus_.write_u8(reg::FIFO_CTRL5, odr | FIFO_MODE_BYPASS); !r) return r;
  return bus_.write_u8(reg::FIFO_CTRL5, odr | FIFO_MODE_CONTINUOUS);
}

Result<std::int64_t> Lsm6ds3::start_streaming(std::int64_t now_ns) {
  restart_temperature(now_ns);
  if (auto r = discard_fifo(); !r) return tl::unexpected(r.error());
  // Gyro turn-on time (~80 ms on the DS3 datasheet ◐); the kernel discards early samples too.
  return 80'000'000;
}

Result<void> Lsm6ds3::read_fifo(std::int64_t now_ns, std::vector<Sample>& out) {
  if (auto r = update_temperature(now_ns); !r) return r;
  std::uint8_t st[4];
  if (auto r = bus_.read(reg::FIFO_STATUS1, st); !r) return r;
  const std::size_t words =
      static_cast<std::size_t>((st[1] & variant_.diff_high_mask) << 8 | st[0]);
  const std::size_t pattern =
      static_cast<std::size_t>((st[3] & FIFO_STATUS4_PATTERN_MASK) << 8 | st[2]) % PATTERN_WORDS;
  if ((st[1] & FIFO_STATUS2_OVER_RUN) || words + PATTERN_WORDS > variant_.fifo_words) {
    count_fifo_overflow();
    logger_->warn("{} on {}: FIFO overrun ({} words); resetting the FIFO", part(), bus_.describe(),
                  words);
    return discard_fifo();
  }
  if (words == 0 || (st[1] & FIFO_STATUS2_FIFO_EMPTY)) {
    count_fifo_empty();
    return {};
  }
  std::size_t skip = 0;
  if (pattern != set_words_) {
    // Out of step: drop the unfinished pattern and the words up to the next pattern start.
    mark_gap();
    skipped_words_ += set_words_;
    set_words_ = 0;
    skip = (PATTERN_WORDS - pattern) % PATTERN_WORDS;
  }
  buf_.resize(words * FIFO_WORD_BYTES);
  if (auto r = bus_.read(reg::FIFO_DATA_OUT_L, buf_); !r) return r;
  for (std::size_t w = 0; w < words; ++w) {
    if (skip > 0) {
      --skip;
      ++skipped_words_;
      continue;
    }
    set_[set_words_++] = st_lsm6dsx::le16(buf_.data() + w * FIFO_WORD_BYTES);
    if (set_words_ == PATTERN_WORDS) {
      set_words_ = 0;
      Sample s = convert_.sample(set_);
      s.temp_c = temperature_c();
      emit(s, out);
    }
  }
  return {};
}

}  // namespace quatd::drivers::chips
