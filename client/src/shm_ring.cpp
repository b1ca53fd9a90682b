// SPDX-License-Identifier: MIT
// The ring's seqlocks (the memory-order argument is at read_slot()). Every word that the writer
// stores while readers may load it is accessed through std::atomic_ref, the frame's bytes as
// relaxed 64-bit words, so the protocol is free of data races in the C++ sense (and clean under
// ThreadSanitizer), and a reader's copy costs the same as a memcpy on x86-64 and AArch64.
#include "quatd/client/shm_ring.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <climits>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>

#include <fmt/format.h>

namespace quatd::client {
namespace {

static_assert(std::atomic_ref<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic_ref<std::uint32_t>::is_always_lock_free);

// Readers map the ring read-only; an atomic load of a naturally aligned word never writes it
// (a plain load on every target quatd builds for), so the const_cast below only meets
// std::atomic_ref's signature, which has no const form before C++26.
std::atomic_ref<std::uint64_t> word64(const std::uint8_t* p) noexcept {
  return std::atomic_ref<std::uint64_t>(
      *reinterpret_cast<std::uint64_t*>(const_cast<std::uint8_t*>(p)));
}
std::atomic_ref<std::uint32_t> word32(const std::uint8_t* p) noexcept {
  return std::atomic_ref<std::uint32_t>(
      *reinterpret_cast<std::uint32_t*>(const_cast<std::uint8_t*>(p)));
}

// The seqlock word of a slot holds 2k+1 while record k is written into it and 2k+2 once it is
// complete (0: never written); this is the record index it names.
std::uint64_t record_of(std::uint64_t lock) noexcept {
  return lock % 2 == 1 ? (lock - 1) / 2 : lock / 2 - 1;
}

std::system_error sys_error(const char* what) {
  return {errno, std::generic_category(), what};
}

long futex(const std::uint8_t* word, int op, std::uint32_t value, const timespec* timeout) {
  // Not FUTEX_PRIVATE_FLAG: the waiters are in other processes, the word in a shared mapping.
  return ::syscall(SYS_futex, word, op, value, timeout, nullptr, 0);
}

std::int64_t monotonic_ms() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1'000'000;
}

}  // namespace

RingGeometry ring_geometry(std::size_t frame_size, std::uint32_t slot_count) {
  if (frame_size < kFrameHeaderSize || frame_size % 8 != 0 || frame_size > 4096)
    throw std::invalid_argument(fmt::format("ring: frame size {} is no frame's", frame_size));
  if (slot_count < 2 || !std::has_single_bit(slot_count) || slot_count > (1u << 20))
    throw std::invalid_argument(
        fmt::format("ring: {} slots (expected a power of two in [2, 1048576])", slot_count));
  RingGeometry g;
  g.frame_size = static_cast<std::uint32_t>(frame_size);
  // A cache line per slot at least: two slots never share one, so the writer filling one does
  // not disturb readers copying its neighbour.
  g.slot_size = static_cast<std::uint32_t>((ring_offset::kSlotFrame + frame_size + 63) / 64 * 64);
  g.slot_count = slot_count;
  return g;
}

ShmRingWriter::ShmRingWriter(std::size_t frame_size, std::uint32_t slot_count)
    : geometry_(ring_geometry(frame_size, slot_count)) {
  fd_ = ::memfd_create("quatd-ring", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  if (fd_ < 0) throw sys_error("memfd_create");
  const std::size_t bytes = geometry_.bytes();
  void* p = MAP_FAILED;
  if (::ftruncate(fd_, static_cast<off_t>(bytes)) == 0)
    p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
  // F_SEAL_FUTURE_WRITE after this mapping: it keeps writing, while every later mapping or
  // write(), whoever holds the descriptor, is refused; so a reader can neither corrupt the ring
  // for the others nor shrink it under them (a shrunk mapping faults with SIGBUS).
  if (p == MAP_FAILED ||
      ::fcntl(fd_, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_FUTURE_WRITE | F_SEAL_SEAL) !=
          0) {
    const auto e = sys_error(p == MAP_FAILED ? "sizing the ring" : "sealing the ring");
    if (p != MAP_FAILED) ::munmap(p, bytes);
    ::close(fd_);
    throw e;
  }
  base_ = static_cast<std::uint8_t*>(p);
  // The memfd starts zeroed: write sequence 0, state live, every slot empty (lock 0).
  std::memcpy(base_ + ring_offset::kMagic, kRingMagic.data(), kRingMagic.size());
  const auto put32 = [this](std::size_t at, std::uint32_t v) { std::memcpy(base_ + at, &v, 4); };
  put32(ring_offset::kVersion, kRingVersion);
  put32(ring_offset::kHeaderSize, static_cast<std::uint32_t>(kRingHeaderSize));
  put32(ring_offset::kSlotSize, geometry_.slot_size);
  put32(ring_offset::kSlotCount, geometry_.slot_count);
  put32(ring_offset::kFrameSize, geometry_.frame_size);
}

ShmRingWriter::~ShmRingWriter() {
  if (base_) ::munmap(base_, geometry_.bytes());
  if (fd_ >= 0) ::close(fd_);
}

bool ShmRingWriter::write(std::span<const std::uint8_t> frame) noexcept {
  if (frame.size() != geometry_.frame_size) return false;
  const std::uint64_t k = written_;
  std::uint8_t* slot =
      base_ + kRingHeaderSize + std::size_t{geometry_.slot_size} * (k & (geometry_.slot_count - 1));
  const auto lock = word64(slot + ring_offset::kSlotLock);
  // Odd first, and the release fence orders it before every data store below: a reader that
  // sees any of them sees the odd value (or a later one) on its second load (read_slot()).
  lock.store(2 * k + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  std::uint8_t* data = slot + ring_offset::kSlotFrame;
  for (std::size_t i = 0; i < frame.size(); i += 8) {
    std::uint64_t v = 0;
    std::memcpy(&v, frame.data() + i, 8);
    word64(data + i).store(v, std::memory_order_relaxed);
  }
  lock.store(2 * k + 2, std::memory_order_release);
  written_ = k + 1;
  word64(base_ + ring_offset::kWriteSeq).store(written_, std::memory_order_release);
  return true;
}

void ShmRingWriter::wake() noexcept {
  word32(base_ + ring_offset::kWake).fetch_add(1, std::memory_order_release);
  futex(base_ + ring_offset::kWake, FUTEX_WAKE, INT_MAX, nullptr);
}

void ShmRingWriter::end() noexcept {
  word32(base_ + ring_offset::kState).store(kRingStateEnded, std::memory_order_release);
  wake();
}

namespace detail {

// Why a torn copy is always detected (the classic seqlock with fences, as in H.-J. Boehm,
// "Can seqlocks get along with programming language memory models?", MSPC 2012):
// - the writer stores lock = 2k+1 (relaxed), then a release fence F, then the data words
//   (relaxed), then lock = 2k+2 (release);
// - the reader loads s1 = lock (acquire), copies the words (relaxed), then an acquire fence G,
//   then s2 = lock (relaxed), and keeps the copy only when s1 == s2 == 2·index+2.
// If any word the reader copied came from a later write (record k > index into this slot),
// that store follows F in the writer, and the reader's load of it precedes G, so F
// synchronizes with G: the writer's lock = 2k+1 happens before the load of s2, which therefore
// reads 2k+1 or later (the lock only grows), not s1. If every word came from record index or
// earlier stores, s1 = 2·index+2 read with acquire from the release store that followed record
// index's data makes those stores visible, so every word is record index's. Hence a kept copy
// is exactly record index.
SlotResult read_slot(const std::uint8_t* slot, std::uint64_t index, std::span<std::uint8_t> out,
                     void (*between)(void*), void* context) noexcept {
  const auto lock = word64(slot + ring_offset::kSlotLock);
  const std::uint64_t want = 2 * index + 2;
  const std::uint64_t s1 = lock.load(std::memory_order_acquire);
  if (s1 < want) return {SlotRead::kNotYet, 0};
  if (s1 > want) return {SlotRead::kOverwritten, record_of(s1)};
  const std::uint8_t* data = slot + ring_offset::kSlotFrame;
  for (std::size_t i = 0; i + 8 <= out.size(); i += 8) {
    const std::uint64_t v = word64(data + i).load(std::memory_order_relaxed);
    std::memcpy(out.data() + i, &v, 8);
  }
  if (between) between(context);
  std::atomic_thread_fence(std::memory_order_acquire);
  const std::uint64_t s2 = lock.load(std::memory_order_relaxed);
  if (s2 != s1) return {SlotRead::kTorn, record_of(s2)};
  return {SlotRead::kOk, 0};
}

std::uint64_t ring_written(const std::uint8_t* base) noexcept {
  return word64(base + ring_offset::kWriteSeq).load(std::memory_order_acquire);
}

std::optional<std::span<const std::uint8_t>> RingCursor::next_bytes(
    const std::uint8_t* base, const RingGeometry& geometry, std::span<std::uint8_t> buf) noexcept {
  const std::uint64_t n = geometry.slot_count;
  for (;;) {
    const std::uint8_t* slot =
        base + kRingHeaderSize + std::size_t{geometry.slot_size} * (next & (n - 1));
    const auto r = read_slot(slot, next, buf);
    if (r.what == SlotRead::kOk) {
      ++next;
      return std::span<const std::uint8_t>(buf);
    }
    if (r.what == SlotRead::kNotYet) return std::nullopt;
    // Lost: the slot holds (or is getting) record r.newer ≥ next + n, so every record up to
    // r.newer − n is gone; with the writer's count w, records before w − n are gone too. Skip
    // to the oldest that may still be there (should the writer overwrite it meanwhile, its
    // seqlock says so and this goes round again). What is skipped is counted exactly: records
    // are returned in order, each at most once, and every index passed over is counted here.
    std::uint64_t to = r.newer + 1 - n;
    const std::uint64_t w = ring_written(base);
    if (w >= n && w - n > to) to = w - n;
    if (to <= next) to = next + 1;
    missed += to - next;
    next = to;
  }
}

}  // namespace detail

ShmReader::ShmReader(int memfd, std::optional<std::uint64_t> start) : fd_(memfd) {
  std::size_t mapped = 0;
  try {
    if (fd_ < 0) throw std::runtime_error("ring: no descriptor");
    const int seals = ::fcntl(fd_, F_GET_SEALS);
    if (seals < 0 || !(seals & F_SEAL_SHRINK))
      throw std::runtime_error("ring: the descriptor is not a memfd sealed against shrinking");
    struct stat st {};
    if (::fstat(fd_, &st) != 0) throw sys_error("ring: fstat");
    const auto size = static_cast<std::size_t>(st.st_size);
    if (size < kRingHeaderSize)
      throw std::runtime_error(fmt::format("ring: {} bytes, shorter than its header", size));
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd_, 0);
    if (p == MAP_FAILED) throw sys_error("ring: mmap");
    base_ = static_cast<const std::uint8_t*>(p);
    mapped = size;
    const auto get32 = [this](std::size_t at) {
      std::uint32_t v = 0;
      std::memcpy(&v, base_ + at, 4);
      return v;
    };
    if (std::memcmp(base_, kRingMagic.data(), kRingMagic.size()) != 0)
      throw std::runtime_error("ring: bad magic (not a quatd ring)");
    if (get32(ring_offset::kVersion) != kRingVersion)
      throw std::runtime_error(fmt::format("ring: version {} (this client reads version {})",
                                           get32(ring_offset::kVersion), kRingVersion));
    if (get32(ring_offset::kHeaderSize) != kRingHeaderSize)
      throw std::runtime_error(fmt::format("ring: header of {} bytes (expected {})",
                                           get32(ring_offset::kHeaderSize), kRingHeaderSize));
    RingGeometry g;
    try {
      g = ring_geometry(get32(ring_offset::kFrameSize), get32(ring_offset::kSlotCount));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
    if (g.slot_size != get32(ring_offset::kSlotSize) || g.bytes() > size)
      throw std::runtime_error(fmt::format("ring: {} slots of {} bytes do not fit its {} bytes",
                                           g.slot_count, get32(ring_offset::kSlotSize), size));
    ::munmap(const_cast<std::uint8_t*>(base_), size);
    base_ = nullptr;
    p = ::mmap(nullptr, g.bytes(), PROT_READ, MAP_SHARED, fd_, 0);
    if (p == MAP_FAILED) throw sys_error("ring: mmap");
    base_ = static_cast<const std::uint8_t*>(p);
    mapped = g.bytes();
    geometry_ = g;
  } catch (...) {
    if (base_) ::munmap(const_cast<std::uint8_t*>(base_), mapped);
    base_ = nullptr;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw;
  }
  buf_.resize(geometry_.frame_size);
  // A start past what is written would wait for records that are not the ones asked for.
  cursor_.next = start ? std::min(*start, written()) : written();
}

ShmReader::ShmReader(ShmReader&& o) noexcept
    : fd_(o.fd_),
      base_(o.base_),
      geometry_(o.geometry_),
      cursor_(o.cursor_),
      buf_(std::move(o.buf_)) {
  o.fd_ = -1;
  o.base_ = nullptr;
}

ShmReader& ShmReader::operator=(ShmReader&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = o.fd_;
    base_ = o.base_;
    geometry_ = o.geometry_;
    cursor_ = o.cursor_;
    buf_ = std::move(o.buf_);
    o.fd_ = -1;
    o.base_ = nullptr;
  }
  return *this;
}

ShmReader::~ShmReader() {
  release();
}

void ShmReader::release() noexcept {
  if (base_) ::munmap(const_cast<std::uint8_t*>(base_), geometry_.bytes());
  if (fd_ >= 0) ::close(fd_);
  base_ = nullptr;
  fd_ = -1;
}

std::uint64_t ShmReader::written() const noexcept {
  return detail::ring_written(base_);
}

bool ShmReader::ended() const noexcept {
  return word32(base_ + ring_offset::kState).load(std::memory_order_acquire) != kRingStateLive &&
         cursor_.next >= written();
}

std::optional<std::span<const std::uint8_t>> ShmReader::next_bytes() noexcept {
  return cursor_.next_bytes(base_, geometry_, buf_);
}

std::optional<Frame> ShmReader::next() noexcept {
  const auto bytes = next_bytes();
  if (!bytes) return std::nullopt;
  return decode_frame(*bytes);
}

bool ShmReader::wait(int timeout_ms) {
  const std::int64_t deadline = monotonic_ms() + timeout_ms;
  const std::uint8_t* wake = base_ + ring_offset::kWake;
  for (;;) {
    // The word is read before the ring is looked at: a record written after the look comes with
    // a wake-up that changes the word, and FUTEX_WAIT on the old value then returns at once.
    const std::uint32_t seen = word32(wake).load(std::memory_order_acquire);
    if (written() > cursor_.next) return true;
    if (ended()) return false;
    const std::int64_t left = deadline - monotonic_ms();
    if (left <= 0) return false;
    const timespec ts{static_cast<time_t>(left / 1000), static_cast<long>(left % 1000) * 1'000'000};
    if (futex(wake, FUTEX_WAIT, seen, &ts) != 0 && errno != EAGAIN && errno != EINTR &&
        errno != ETIMEDOUT)
      throw sys_error("ring: futex wait");
  }
}

std::optional<Frame> ShmReader::wait_next(int timeout_ms) {
  const std::int64_t deadline = monotonic_ms() + timeout_ms;
  for (;;) {
    if (auto f = next()) return f;
    const std::int64_t left = deadline - monotonic_ms();
    if (left <= 0 || !wait(static_cast<int>(left))) return next();
  }
}

}  // namespace quatd::client
