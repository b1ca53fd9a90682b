// SPDX-License-Identifier: MIT
// ChipDriver: the state machine every I2C chip driver shares (Reset → WaitForReset →
// Configure → FifoRead), with time passed in, a configuration table that is written, verified
// and periodically re-checked, and one named counter per fault kind. Chip drivers fill in the
// chip-specific steps; the bus is handed in, so sim's register models can stand in for chips.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "quatd/drivers/i2c/register_config.hpp"
#include "quatd/drivers/register_bus.hpp"
#include "quatd/drivers/sample.hpp"
#include "quatd/drivers/source.hpp"

namespace spdlog {
class logger;
}

namespace quatd::drivers::i2c {

enum class ChipState {
  kReset,         ///< about to write the reset command
  kWaitForReset,  ///< reset written; waiting for the chip to come back
  kConfigure,     ///< writing and verifying the configuration table
  kFifoRead,      ///< streaming: reading the FIFO
};
std::string_view to_string(ChipState s) noexcept;

/// Fault counters (monotonic; never reset while the driver lives).
struct ChipCounters {
  std::uint64_t bad_transfer = 0;   ///< bus transfers that failed (NAK, EIO, timeout ...)
  std::uint64_t bad_register = 0;   ///< configuration read back wrong, or wrong WHO_AM_I
  std::uint64_t fifo_overflow = 0;  ///< FIFO overflowed (samples lost; FIFO reset)
  std::uint64_t fifo_empty = 0;     ///< reads that found no complete sample
  std::uint64_t resets = 0;         ///< re-initialisations after a fault (not the first start)
};

/// The options a chip driver needs, already range-checked for type by the URI layer; each
/// driver checks them against what the chip can do and throws drivers::UriError naming the key.
struct ChipOptions {
  /// Requested output data rate, Hz; 0: the chip's default, the rate nearest 1 kHz it offers
  /// (no one default suits every chip: 1000 Hz is not a BMI160 or an ST rate). Each driver
  /// accepts only rates its chip has (MPU: rounded to its divider) and names them otherwise.
  double rate_hz = 0.0;
  int gyro_range_dps = 2000;  ///< full scale, degrees/s
  int accel_range_g = 16;     ///< full scale, g
  double lpf_hz = 0.0;        ///< low-pass bandwidth, Hz; 0 = chip default for the rate
  bool mag = true;            ///< use a magnetometer die when the chip has one
  bool data_ready = false;    ///< route data-ready to the INT pin
};

class ChipDriver {
 public:
  /// Time limits of the state machine (ns).
  static constexpr std::int64_t kResetTimeoutNs = 1'000'000'000;  ///< give up waiting, reset again
  static constexpr std::int64_t kRetryDelayNs = 10'000'000;       ///< after a failed step
  static constexpr int kMaxConsecutiveErrors = 5;  ///< bus errors in a row → re-initialise
  static constexpr int kMaxConfigureAttempts = 3;  ///< verify failures before a reset

  /// Takes the chip's device (one I2C address).
  ChipDriver(std::unique_ptr<RegisterBus> bus, std::shared_ptr<spdlog::logger> logger);
  virtual ~ChipDriver();
  ChipDriver(const ChipDriver&) = delete;
  ChipDriver& operator=(const ChipDriver&) = delete;

  /// Runs whatever is due at `now_ns`; in kFifoRead reads the FIFO and appends the samples in
  /// order (t_ns left 0: the caller timestamps them; the first sample after a FIFO reset or
  /// re-initialisation carries kSampleAfterGap). Returns the time it wants to be called again.
  std::int64_t step(std::int64_t now_ns, std::vector<Sample>& out);

  /// Forces a re-initialisation (counted in resets).
  void request_reset(std::string_view why);

  [[nodiscard]] ChipState state() const noexcept { return state_; }
  [[nodiscard]] const ChipCounters& counters() const noexcept { return counters_; }
  /// Chip-specific extra counters (e.g. magnetometer faults), appended to `out`.
  virtual void extra_counters(std::vector<Counter>& out) const;

  /// "MPU-9250", "ICM-42688-P".
  [[nodiscard]] virtual std::string_view part() const = 0;
  /// The output period the configuration selects, ns (nominal: the chip's oscillator is off by
  /// up to a few percent).
  [[nodiscard]] virtual std::int64_t nominal_period_ns() const = 0;
  /// How often the periodic check reads one configuration row, ns.
  std::int64_t check_interval_ns = 100'000'000;

 protected:
  /// Writes the reset command.
  virtual Result<void> start_reset() = 0;
  /// How long the chip needs after the reset command before it answers, ns.
  [[nodiscard]] virtual std::int64_t reset_wait_ns() const = 0;
  /// True once the chip is back with the right WHO_AM_I and its reset flags settled.
  virtual Result<bool> reset_complete() = 0;
  /// The configuration table (written, verified, re-checked one row at a time).
  [[nodiscard]] virtual std::span<const RegisterSetting> configuration() const = 0;
  /// After the table verified: FIFO reset/enable, secondary dies. Returns how long the sensors
  /// need to settle, ns; when it has passed the FIFO is emptied once with discard_fifo() so no
  /// start-up samples are delivered.
  virtual Result<std::int64_t> start_streaming(std::int64_t now_ns) = 0;
  /// Empties the FIFO (FIFO reset / flush) and marks a gap.
  virtual Result<void> discard_fifo() = 0;
  /// Reads what the FIFO holds and appends samples; counts overflow/empty via the helpers.
  virtual Result<void> read_fifo(std::int64_t now_ns, std::vector<Sample>& out) = 0;
  /// Polling interval in kFifoRead, ns (default: one period, at least 1 ms).
  [[nodiscard]] virtual std::int64_t read_interval_ns() const;

  /// Reads an identity register: true when it holds `expected`; otherwise counts a bad
  /// register, logs what it read and returns false (the reset is retried).
  Result<bool> check_identity(std::uint8_t reg, std::uint8_t expected);

  void count_fifo_overflow() noexcept { ++counters_.fifo_overflow; }
  void count_fifo_empty() noexcept { ++counters_.fifo_empty; }
  void count_bad_register() noexcept { ++counters_.bad_register; }
  void count_bad_transfer() noexcept { ++counters_.bad_transfer; }
  /// Marks the next emitted sample as following a gap.
  void mark_gap() noexcept { gap_ = true; }
  /// Call for every emitted sample (applies the gap flag).
  void emit(Sample s, std::vector<Sample>& out);

  std::unique_ptr<RegisterBus> bus_owner_;
  RegisterBus& bus_;
  std::shared_ptr<spdlog::logger> logger_;

 private:
  std::int64_t fail(std::int64_t now_ns, std::string_view what, std::error_code ec);
  std::int64_t step_reset(std::int64_t now_ns);
  std::int64_t step_wait(std::int64_t now_ns);
  std::int64_t step_configure(std::int64_t now_ns);
  std::int64_t step_fifo(std::int64_t now_ns, std::vector<Sample>& out);

  ChipState state_ = ChipState::kReset;
  ChipCounters counters_;
  bool started_once_ = false;
  bool gap_ = true;
  int consecutive_errors_ = 0;
  int configure_attempts_ = 0;
  std::int64_t reset_started_ns_ = 0;
  std::int64_t wake_ns_ = 0;
  std::int64_t next_check_ns_ = 0;
  std::int64_t settled_ns_ = 0;  ///< sensors valid from here; the FIFO is emptied then
  bool settling_ = false;
  std::size_t check_row_ = 0;
};

}  // namespace quatd::drivers::i2c
