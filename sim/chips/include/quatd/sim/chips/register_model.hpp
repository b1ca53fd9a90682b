// SPDX-License-Identifier: MIT
// RegisterModel: the common part of sim's register-level chip models. A model is a register
// file with reset values, a FIFO, data registers and a data-ready output, producing samples
// from a feed at its own (deliberately inaccurate) output rate on a drivers::Clock, plus fault
// injection. Chip models (MPU-6xxx, AK8963, ICM-42688-P) fill in their register semantics.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <system_error>
#include <vector>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/register_bus.hpp"
#include "quatd/drivers/sample.hpp"

namespace quatd::sim {

class FakeDataReadyLine;

/// What the "physics" is at time t (SI units, sensor frame); the model quantises it.
using SampleFeed = std::function<drivers::Sample(std::int64_t t_ns)>;

/// A feed that replays `samples` in order, one per produced sample (the last one repeats).
SampleFeed replay_feed(std::vector<drivers::Sample> samples);

struct ModelParams {
  double rate_error = 0.0;  ///< the oscillator's error: +0.02 = output 2 % faster than nominal
  std::int64_t drdy_latency_ns = 0;  ///< edge time after the sample time
  bool nak_during_reset = true;      ///< reads/writes NAK (ENXIO) while the chip resets
  double reset_time_scale = 1.0;     ///< the chip's reset takes this times its nominal time
  /// Keep every produced sample and the read log (produced(), read_log()) for inspection;
  /// false for a model that runs for hours (memory would grow with every sample).
  bool keep_history = true;
};

class RegisterModel {
 public:
  /// `clock` (not owned) paces the samples; `feed` gives the true values at each sample time.
  RegisterModel(const drivers::Clock& clock, SampleFeed feed, ModelParams params);
  virtual ~RegisterModel();
  RegisterModel(const RegisterModel&) = delete;
  RegisterModel& operator=(const RegisterModel&) = delete;

  /// The RegisterBus operations (FakeI2cAdapter's devices forward here).
  drivers::Result<void> read(std::uint8_t reg, std::span<std::uint8_t> out);
  drivers::Result<void> write(std::uint8_t reg, std::span<const std::uint8_t> data);

  /// Produces the samples due up to the clock's now (also done on every access). Tests call it
  /// after moving the clock so data-ready edges are pending before the source looks.
  void tick();

  // --- fault injection ---
  /// The next `n` transfers fail with `e` (ENXIO: address NAK, EIO: bus error).
  void fail_transfers(std::size_t n, std::errc e);
  /// Every transfer fails with `e` until cleared with nullopt.
  void fail_always(std::optional<std::errc> e);
  /// The WHO_AM_I register reads `value` (also after resets); nullopt = the real value.
  void set_who_am_i(std::optional<std::uint8_t> value);
  /// No data-ready edges while stuck.
  void stick_data_ready(bool stuck) noexcept { drdy_stuck_ = stuck; }
  /// Power glitch: every register back to its reset value, FIFO emptied, without a command.
  void spontaneous_reset();
  /// Fills the FIFO past its capacity now (as if the reader had stalled).
  void overflow_fifo();

  /// Pushes an edge per sample to `line` while the chip's data-ready interrupt is enabled (not
  /// owned; nullptr = no line).
  void attach_data_ready(FakeDataReadyLine* line) noexcept { drdy_ = line; }

  // --- inspection ---
  /// Every sample produced so far with its true time (t_ns) and the value before quantising
  /// (empty unless ModelParams::keep_history).
  [[nodiscard]] const std::vector<drivers::Sample>& produced() const noexcept { return produced_; }
  /// For every whole FIFO frame read out so far, in order: its index in produced() (empty
  /// unless ModelParams::keep_history).
  [[nodiscard]] const std::vector<std::size_t>& read_log() const noexcept { return read_log_; }
  [[nodiscard]] std::uint8_t peek(std::uint8_t reg) const noexcept { return regs_[reg]; }
  [[nodiscard]] std::size_t fifo_bytes() const noexcept { return fifo_.size(); }
  [[nodiscard]] std::uint64_t transfers() const noexcept { return transfers_; }
  [[nodiscard]] std::uint64_t resets() const noexcept { return resets_; }
  /// The true output period, ns (nominal / (1 + rate_error)); 0 while not producing.
  [[nodiscard]] double true_period_ns() const;
  /// When the next sample will be produced (ns on the model's clock), as of the last access or
  /// tick(); nullopt while the chip produces none (reset, sleep, sensors off). A caller that
  /// runs the model on a clock of its own wakes then to tick() it, so that data-ready edges
  /// come on time.
  [[nodiscard]] std::optional<std::int64_t> next_sample_ns() const noexcept;

 protected:
  // --- chip specifics ---
  [[nodiscard]] virtual std::array<std::uint8_t, 256> reset_values() const = 0;
  [[nodiscard]] virtual std::uint8_t who_am_i_register() const = 0;
  /// 0 while the configuration produces no samples (sleep, sensors off).
  [[nodiscard]] virtual std::int64_t nominal_period_ns() const = 0;
  [[nodiscard]] virtual std::size_t fifo_capacity() const { return 0; }
  [[nodiscard]] virtual bool fifo_stop_on_full() const { return true; }
  /// Bytes of one sample in the FIFO as configured (empty = nothing goes into the FIFO).
  virtual void fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) = 0;
  /// The register the FIFO is read through (reads there do not auto-increment), or nullopt.
  [[nodiscard]] virtual std::optional<std::uint8_t> fifo_data_register() const {
    return std::nullopt;
  }
  virtual void latch_data_registers(const drivers::Sample& s) = 0;
  [[nodiscard]] virtual bool data_ready_enabled() const = 0;
  /// A register's value for a read (status registers, FIFO counts); nullopt = the register file.
  virtual std::optional<std::uint8_t> on_read(std::uint8_t reg) = 0;
  /// After a byte was stored: command bits (reset, FIFO flush); may rewrite regs_.
  virtual void on_write(std::uint8_t reg, std::uint8_t value) = 0;
  virtual void on_fifo_overflow() {}
  /// May the bus reach this die at all (the AK8963 needs the MPU's bypass)?
  [[nodiscard]] virtual bool reachable() const { return true; }

  /// Reset as by a command: registers to reset values now; NAKs for `duration_ns`.
  void begin_reset(std::int64_t duration_ns);
  void flush_fifo();
  /// Pops one FIFO byte (0 when empty), keeping the frame bookkeeping.
  std::uint8_t pop_fifo_byte();

  const drivers::Clock& clock_;
  std::array<std::uint8_t, 256> regs_{};
  std::deque<std::uint8_t> fifo_;

 private:
  void produce_until(std::int64_t now_ns);
  void push_fifo_frame(const drivers::Sample& s);
  drivers::Result<void> check_fault();

  SampleFeed feed_;
  ModelParams params_;
  FakeDataReadyLine* drdy_ = nullptr;
  bool drdy_stuck_ = false;
  std::optional<std::uint8_t> who_am_i_override_;
  std::size_t fail_count_ = 0;
  std::errc fail_errc_ = std::errc::io_error;
  std::optional<std::errc> fail_always_;
  std::int64_t reset_until_ns_ = 0;
  std::int64_t configured_period_ns_ = 0;
  double next_sample_ns_ = 0.0;
  std::vector<drivers::Sample> produced_;
  std::size_t produced_count_ = 0;            // kept or not
  std::deque<std::size_t> fifo_frame_index_;  // produced() index of each frame in fifo_
  std::deque<std::size_t> fifo_frame_bytes_;  // its size
  std::size_t front_consumed_ = 0;            // bytes of the front frame already read
  std::vector<std::size_t> read_log_;
  std::vector<std::uint8_t> frame_;
  std::uint64_t transfers_ = 0;
  std::uint64_t resets_ = 0;
};

/// Encoding helpers shared by the models.
std::int16_t quantise(double value, double lsb_per_unit) noexcept;
void put_be16(std::uint8_t* p, std::int16_t v) noexcept;
void put_le16(std::uint8_t* p, std::int16_t v) noexcept;

}  // namespace quatd::sim
