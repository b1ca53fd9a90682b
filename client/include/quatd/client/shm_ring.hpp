// SPDX-License-Identifier: MIT
// The shared-memory ring of a `"transport":"shm"` watch (docs/protocol.md "Shared memory"): a
// sealed memfd holding a header and N fixed-size slots, each holding one binary frame of socket
// protocol v1 (the same bytes the socket would carry) behind its own seqlock. One writer (the
// daemon), any number of readers that never write to it and take no lock and make no system
// call to read; a reader that falls behind learns exactly how many records it missed.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "quatd/client/binary_frame.hpp"

namespace quatd::client {

/// "QATDRING": the first eight bytes of the ring.
inline constexpr std::array<std::uint8_t, 8> kRingMagic{'Q', 'A', 'T', 'D', 'R', 'I', 'N', 'G'};
inline constexpr std::uint32_t kRingVersion = 1;

/// Byte offsets in the header. The header's words are in host byte order (the ring never leaves
/// the host); the frames in the slots are little-endian as on the socket.
namespace ring_offset {
inline constexpr std::size_t kMagic = 0;        ///< 8 bytes, kRingMagic
inline constexpr std::size_t kVersion = 8;      ///< uint32, kRingVersion
inline constexpr std::size_t kHeaderSize = 12;  ///< uint32, offset of slot 0
inline constexpr std::size_t kSlotSize = 16;    ///< uint32, bytes per slot (a multiple of 64)
inline constexpr std::size_t kSlotCount = 20;   ///< uint32, N
inline constexpr std::size_t kFrameSize = 24;   ///< uint32, bytes of the frame in every slot
inline constexpr std::size_t kWriteSeq = 64;    ///< uint64, records written so far
inline constexpr std::size_t kState = 72;       ///< uint32, 0 live, 1 ended (no more records)
inline constexpr std::size_t kWake = 76;        ///< uint32 futex word, +1 per wake-up
inline constexpr std::size_t kSlotLock = 0;     ///< in a slot: uint64 seqlock
inline constexpr std::size_t kSlotFrame = 8;    ///< in a slot: the frame
}  // namespace ring_offset
inline constexpr std::size_t kRingHeaderSize = 128;
inline constexpr std::uint32_t kRingStateLive = 0;
inline constexpr std::uint32_t kRingStateEnded = 1;

/// The shape of a ring: slots of `slot_size` bytes (a seqlock word and one frame of
/// `frame_size` bytes, rounded up to a cache line), `slot_count` of them.
struct RingGeometry {
  std::uint32_t frame_size = 0;
  std::uint32_t slot_size = 0;
  std::uint32_t slot_count = 0;
  /// Bytes of the whole mapping.
  [[nodiscard]] std::size_t bytes() const noexcept {
    return kRingHeaderSize + std::size_t{slot_size} * slot_count;
  }
  friend bool operator==(const RingGeometry&, const RingGeometry&) = default;
};
/// The geometry for frames of `frame_size` bytes (a multiple of 8) and `slot_count` slots (a
/// power of two); throws std::invalid_argument otherwise.
RingGeometry ring_geometry(std::size_t frame_size, std::uint32_t slot_count);

/// The daemon's side: creates the memfd (sized, then sealed: F_SEAL_SHRINK | F_SEAL_GROW |
/// F_SEAL_FUTURE_WRITE | F_SEAL_SEAL, so no one but this mapping can write it and no one can
/// shrink it under a reader), maps it and writes records into it.
class ShmRingWriter {
 public:
  /// Throws std::system_error (memfd_create, ftruncate, mmap, fcntl) or std::invalid_argument.
  ShmRingWriter(std::size_t frame_size, std::uint32_t slot_count);
  ~ShmRingWriter();
  ShmRingWriter(const ShmRingWriter&) = delete;
  ShmRingWriter& operator=(const ShmRingWriter&) = delete;

  /// Writes one frame (exactly geometry().frame_size bytes) into the next slot; false, and
  /// nothing written, for any other size. Never waits for a reader.
  bool write(std::span<const std::uint8_t> frame) noexcept;
  /// Wakes the readers blocked in ShmReader::wait_next() (one FUTEX_WAKE, however many wait):
  /// called once per batch of writes.
  void wake() noexcept;
  /// No more records: readers' ended() becomes true once they have read the last one.
  void end() noexcept;

  /// The memfd readers map (read-only: the seals refuse them a writable mapping).
  [[nodiscard]] int memfd() const noexcept { return fd_; }
  [[nodiscard]] const RingGeometry& geometry() const noexcept { return geometry_; }
  /// Records written so far.
  [[nodiscard]] std::uint64_t written() const noexcept { return written_; }
  /// The writer's own mapping of the ring (tests read it there: ThreadSanitizer knows memory by
  /// address, and a reader's separate mapping of the same pages would hide every race from it).
  [[nodiscard]] const std::uint8_t* mapping() const noexcept { return base_; }

 private:
  int fd_ = -1;
  std::uint8_t* base_ = nullptr;
  RingGeometry geometry_;
  std::uint64_t written_ = 0;
};

namespace detail {
/// What one attempt to read record `index` from its slot found.
enum class SlotRead {
  kOk,           ///< `out` holds the record, intact
  kNotYet,       ///< the slot holds an older record or is being written with this one
  kOverwritten,  ///< the slot holds a newer record: `index` is lost; `newer` is the newer's index
  kTorn,         ///< the slot changed while it was copied (the writer lapped the reader)
};
struct SlotResult {
  SlotRead what = SlotRead::kNotYet;
  std::uint64_t newer = 0;  ///< kOverwritten, kTorn: the record the slot holds or is getting
};
/// One seqlock read of record `index` from `slot` into `out` (frame_size bytes, a multiple of
/// 8). `between`, when set, runs after the copy and before the check (tests use it to write
/// into the slot mid-read).
SlotResult read_slot(const std::uint8_t* slot, std::uint64_t index, std::span<std::uint8_t> out,
                     void (*between)(void*) = nullptr, void* context = nullptr) noexcept;
/// Records written to the ring mapped at `base`.
std::uint64_t ring_written(const std::uint8_t* base) noexcept;
/// A reading position in a ring and the records skipped on the way: ShmReader's reading over
/// any mapping of the ring.
struct RingCursor {
  std::uint64_t next = 0;    ///< ring index of the next record to read
  std::uint64_t missed = 0;  ///< records overwritten before they were read
  /// The next record copied into `buf` (geometry.frame_size bytes), or nullopt when none is new.
  std::optional<std::span<const std::uint8_t>> next_bytes(const std::uint8_t* base,
                                                          const RingGeometry& geometry,
                                                          std::span<std::uint8_t> buf) noexcept;
};
}  // namespace detail

/// A client's side: maps a ring read-only and reads its records in order from the moment it was
/// attached.
class ShmReader {
 public:
  /// Takes ownership of `memfd` (closed by the destructor, also when this throws); checks that
  /// it is sealed against shrinking and that its header is a ring of this version whose
  /// geometry fits its size; throws std::runtime_error naming what is wrong. The first record
  /// read is ring index `start` (a WATCH answer's `ring.start`: every record after the answer
  /// is then read or counted as missed); nullopt: the next record written from now on.
  explicit ShmReader(int memfd, std::optional<std::uint64_t> start = std::nullopt);
  ShmReader(ShmReader&& other) noexcept;
  ShmReader& operator=(ShmReader&& other) noexcept;
  ShmReader(const ShmReader&) = delete;
  ShmReader& operator=(const ShmReader&) = delete;
  ~ShmReader();

  /// The next record's bytes (valid until the next call), or nullopt when no new record has
  /// been written. Records overwritten before this reader got to them are skipped and counted
  /// in missed(); a record is never returned torn. No system call.
  std::optional<std::span<const std::uint8_t>> next_bytes() noexcept;
  /// next_bytes() decoded (nullopt also for bytes that are no frame, which the daemon never
  /// writes).
  std::optional<Frame> next() noexcept;
  /// Waits at most `timeout_ms` (FUTEX_WAIT on the header's wake word) until a record is there
  /// to read; false on timeout or once the ring has ended. Reads nothing.
  bool wait(int timeout_ms);
  /// next(), after wait() when no record is there; nullopt on timeout or once the ring has
  /// ended.
  std::optional<Frame> wait_next(int timeout_ms);

  /// Records written since this reader attached that it skipped because they were overwritten.
  [[nodiscard]] std::uint64_t missed() const noexcept { return cursor_.missed; }
  /// Ring index of the next record this reader will return.
  [[nodiscard]] std::uint64_t position() const noexcept { return cursor_.next; }
  /// Records written to the ring so far (by the writer, whether read or not).
  [[nodiscard]] std::uint64_t written() const noexcept;
  /// The writer ended the ring and this reader has read (or missed) every record.
  [[nodiscard]] bool ended() const noexcept;
  [[nodiscard]] const RingGeometry& geometry() const noexcept { return geometry_; }

 private:
  void release() noexcept;

  int fd_ = -1;
  const std::uint8_t* base_ = nullptr;
  RingGeometry geometry_;
  detail::RingCursor cursor_;
  std::vector<std::uint8_t> buf_;
};

}  // namespace quatd::client
