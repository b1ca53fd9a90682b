// SPDX-License-Identifier: MIT
// The shared-memory ring (client/shm_ring.hpp): records round-trip in order, slots are reused,
// a reader that stalls learns exactly how many records it missed, a copy the writer overwrote
// mid-read is never returned, readers cannot write the ring, and one writer with several reader
// threads (and a reader process killed mid-read) leaves every record a reader keeps intact.
#include "quatd/client/shm_ring.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace quatd::client {
namespace {

// A quaternion frame whose every field follows from `seq`, so a reader can tell an intact one
// from a mix of two.
std::vector<std::uint8_t> ring_test_frame(std::uint64_t seq) {
  Frame f;
  f.format = FrameFormat::kQuaternion;
  f.seq = seq;
  f.t_ns = static_cast<std::int64_t>(seq) * 7 + 3;
  f.flags = static_cast<std::uint16_t>(seq & 0xffffu);
  const double v = static_cast<double>(seq);
  f.values = {v, v + 0.25, v + 0.5, v + 0.75};
  f.count = 4;
  std::vector<std::uint8_t> out(encoded_size(f));
  encode_frame(f, out);
  return out;
}

bool ring_test_intact(const Frame& f) {
  const double v = static_cast<double>(f.seq);
  return f.t_ns == static_cast<std::int64_t>(f.seq) * 7 + 3 &&
         f.flags == static_cast<std::uint16_t>(f.seq & 0xffffu) && f.values[0] == v &&
         f.values[1] == v + 0.25 && f.values[2] == v + 0.5 && f.values[3] == v + 0.75;
}

constexpr std::size_t kQuatFrame = 56;

ShmReader attach(const ShmRingWriter& w) {
  return ShmReader(::dup(w.memfd()));
}

TEST(ShmRing, GeometryRoundsSlotsToCacheLines) {
  const RingGeometry g = ring_geometry(kQuatFrame, 8);
  EXPECT_EQ(g.slot_size, 64u);  // 8-byte lock + 56-byte frame
  EXPECT_EQ(ring_geometry(96, 8).slot_size, 128u);
  EXPECT_EQ(g.bytes(), kRingHeaderSize + 8 * 64);
  EXPECT_THROW(ring_geometry(kQuatFrame, 12), std::invalid_argument);  // not a power of two
  EXPECT_THROW(ring_geometry(57, 8), std::invalid_argument);
}

TEST(ShmRing, RecordsRoundTripInOrder) {
  ShmRingWriter w(kQuatFrame, 8);
  ShmReader r = attach(w);
  EXPECT_FALSE(r.next());
  for (std::uint64_t s = 10; s < 13; ++s)
    ASSERT_TRUE(w.write(ring_test_frame(s)));
  for (std::uint64_t s = 10; s < 13; ++s) {
    const auto f = r.next();
    ASSERT_TRUE(f) << s;
    EXPECT_EQ(f->seq, s);
    EXPECT_TRUE(ring_test_intact(*f));
  }
  EXPECT_FALSE(r.next());
  EXPECT_EQ(r.missed(), 0u);
  EXPECT_EQ(r.position(), 3u);
}

TEST(ShmRing, BytesAreTheSocketsFrame) {
  ShmRingWriter w(kQuatFrame, 4);
  ShmReader r = attach(w);
  const auto frame = ring_test_frame(42);
  ASSERT_TRUE(w.write(frame));
  const auto bytes = r.next_bytes();
  ASSERT_TRUE(bytes);
  EXPECT_TRUE(std::equal(bytes->begin(), bytes->end(), frame.begin(), frame.end()));
}

TEST(ShmRing, AReaderStartsAtTheRecordsWrittenAfterItAttached) {
  ShmRingWriter w(kQuatFrame, 8);
  ASSERT_TRUE(w.write(ring_test_frame(0)));
  ShmReader r = attach(w);
  EXPECT_FALSE(r.next());
  ASSERT_TRUE(w.write(ring_test_frame(1)));
  EXPECT_EQ(r.next()->seq, 1u);
}

TEST(ShmRing, SlotsAreReusedAroundTheRing) {
  ShmRingWriter w(kQuatFrame, 4);
  ShmReader r = attach(w);
  for (std::uint64_t s = 0; s < 11; ++s) {
    ASSERT_TRUE(w.write(ring_test_frame(s)));
    const auto f = r.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->seq, s);
  }
  EXPECT_EQ(r.missed(), 0u);
}

TEST(ShmRing, AStalledReaderKnowsExactlyHowManyItMissed) {
  ShmRingWriter w(kQuatFrame, 8);
  ShmReader r = attach(w);
  // The reader sleeps while the writer goes round the ring three and a half times; the writer
  // never waits for it.
  for (std::uint64_t s = 0; s < 29; ++s)
    ASSERT_TRUE(w.write(ring_test_frame(s)));
  std::vector<std::uint64_t> got;
  while (const auto f = r.next()) {
    EXPECT_TRUE(ring_test_intact(*f));
    got.push_back(f->seq);
  }
  ASSERT_FALSE(got.empty());
  // What it got is the tail, in order; what it missed is everything before, counted exactly.
  EXPECT_EQ(got.back(), 28u);
  for (std::size_t i = 1; i < got.size(); ++i)
    EXPECT_EQ(got[i], got[i - 1] + 1);
  EXPECT_EQ(r.missed(), got.front());
  EXPECT_EQ(r.missed() + got.size(), 29u);
  // Then it keeps up again and misses nothing more.
  ASSERT_TRUE(w.write(ring_test_frame(29)));
  EXPECT_EQ(r.next()->seq, 29u);
  EXPECT_EQ(r.missed() + got.size() + 1, 30u);
}

// A slot on the stack, written by hand: the seqlock check alone.
struct alignas(64) FakeSlot {
  std::uint64_t lock = 0;
  std::array<std::uint64_t, 7> data{};
};

TEST(ShmRing, ARecordBeingWrittenIsNotReadYet) {
  FakeSlot slot;
  slot.lock = 2 * 5 + 1;  // record 5 half written
  std::array<std::uint8_t, kQuatFrame> out{};
  const auto r = detail::read_slot(reinterpret_cast<const std::uint8_t*>(&slot), 5, out);
  EXPECT_EQ(r.what, detail::SlotRead::kNotYet);
}

TEST(ShmRing, ACopyTornByTheWriterIsDetected) {
  FakeSlot slot;
  slot.lock = 2 * 5 + 2;  // record 5 complete
  slot.data.fill(5);
  std::array<std::uint8_t, kQuatFrame> out{};
  // Between the copy and the check the writer laps the reader: record 5 + 8 begins in the slot.
  const auto lap = [](void* p) {
    auto* s = static_cast<FakeSlot*>(p);
    s->lock = 2 * 13 + 1;
    s->data[0] = 13;
  };
  const auto r =
      detail::read_slot(reinterpret_cast<const std::uint8_t*>(&slot), 5, out, lap, &slot);
  EXPECT_EQ(r.what, detail::SlotRead::kTorn);
  EXPECT_EQ(r.newer, 13u);
  // Untouched, the same slot reads back fine.
  FakeSlot calm;
  calm.lock = 2 * 5 + 2;
  EXPECT_EQ(detail::read_slot(reinterpret_cast<const std::uint8_t*>(&calm), 5, out).what,
            detail::SlotRead::kOk);
}

struct LapContext {
  ShmRingWriter* writer;
  std::uint64_t next;
};

TEST(ShmRing, AReaderLappedMidCopyDropsTheCopyAndCountsIt) {
  ShmRingWriter w(kQuatFrame, 4);
  ShmReader r = attach(w);
  ASSERT_TRUE(w.write(ring_test_frame(0)));
  // Read record 0's slot as ShmReader does, with the writer going once round the ring mid-copy.
  LapContext ctx{&w, 1};
  const auto lap = [](void* p) {
    auto* c = static_cast<LapContext*>(p);
    for (int i = 0; i < 4; ++i)
      c->writer->write(ring_test_frame(c->next++));
  };
  std::array<std::uint8_t, kQuatFrame> out{};
  // Slot 0 of the mapping the reader uses (the header first).
  const auto* base = static_cast<const std::uint8_t*>(
      ::mmap(nullptr, w.geometry().bytes(), PROT_READ, MAP_SHARED, w.memfd(), 0));
  ASSERT_NE(base, MAP_FAILED);
  const auto res = detail::read_slot(base + kRingHeaderSize, 0, out, lap, &ctx);
  EXPECT_EQ(res.what, detail::SlotRead::kTorn);
  EXPECT_EQ(res.newer, 4u);
  ::munmap(const_cast<std::uint8_t*>(base), w.geometry().bytes());
  // The reader itself then skips record 0 (now gone) and counts it.
  std::vector<std::uint64_t> got;
  while (const auto f = r.next())
    got.push_back(f->seq);
  EXPECT_EQ(got, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(r.missed(), 1u);
}

TEST(ShmRing, TheWriterRefusesAFrameOfAnotherSize) {
  ShmRingWriter w(kQuatFrame, 4);
  const std::vector<std::uint8_t> short_frame(48);
  EXPECT_FALSE(w.write(short_frame));
  EXPECT_EQ(w.written(), 0u);
}

TEST(ShmRing, ReadersCannotWriteTheRing) {
  ShmRingWriter w(kQuatFrame, 4);
  // Whoever holds the descriptor: no writable mapping, no write(), no shrinking.
  void* p = ::mmap(nullptr, w.geometry().bytes(), PROT_READ | PROT_WRITE, MAP_SHARED, w.memfd(), 0);
  EXPECT_EQ(p, MAP_FAILED);
  EXPECT_EQ(::pwrite(w.memfd(), "x", 1, 0), -1);
  EXPECT_NE(::ftruncate(w.memfd(), 64), 0);
  ShmReader r = attach(w);
  ASSERT_TRUE(w.write(ring_test_frame(1)));
  EXPECT_EQ(r.next()->seq, 1u);
}

TEST(ShmRing, AnUnsealedOrForeignDescriptorIsRefusedWithAReason) {
  const int plain = ::memfd_create("not-a-ring", MFD_CLOEXEC);
  ASSERT_GE(plain, 0);
  ASSERT_EQ(::ftruncate(plain, 4096), 0);
  try {
    ShmReader r(plain);
    ADD_FAILURE() << "an unsealed memfd was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sealed"), std::string::npos) << e.what();
  }
  const int sealed = ::memfd_create("zeros", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  ASSERT_EQ(::ftruncate(sealed, 4096), 0);
  ASSERT_EQ(::fcntl(sealed, F_ADD_SEALS, F_SEAL_SHRINK), 0);
  try {
    ShmReader r(sealed);
    ADD_FAILURE() << "a ring without magic was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos) << e.what();
  }
}

TEST(ShmRing, AnEndedRingEndsItsReadersAfterTheLastRecord) {
  ShmRingWriter w(kQuatFrame, 4);
  ShmReader r = attach(w);
  ASSERT_TRUE(w.write(ring_test_frame(0)));
  w.end();
  EXPECT_FALSE(r.ended());  // a record is left
  ASSERT_TRUE(r.wait_next(1000));
  EXPECT_TRUE(r.ended());
  EXPECT_FALSE(r.wait_next(60'000));  // returns at once, not after the timeout
}

TEST(ShmRing, AWaitingReaderIsWokenByTheWriter) {
  ShmRingWriter w(kQuatFrame, 4);
  ShmReader r = attach(w);
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    w.write(ring_test_frame(7));
    w.wake();
  });
  const auto f = r.wait_next(60'000);
  writer.join();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->seq, 7u);
}

// One writer thread and several reader threads on a small ring, so that readers are lapped
// often (the last one pauses now and then, so that it surely is, copies included): every record
// a reader keeps is intact, in strictly increasing order, the ring index it was read at is its
// seq, and what a reader got plus what it missed is every record written after it attached.
// Clean under the ThreadSanitizer build (-DQUATD_TSAN=ON), which reports the race if the writer
// stores the frame's words without atomics.
TEST(ShmRingStress, OneWriterSeveralReadersNeverSeeATornRecord) {
  constexpr std::uint64_t kRecords = 200'000;
  constexpr int kReaders = 4;
  ShmRingWriter w(kQuatFrame, 64);
  std::vector<ShmReader> readers;
  for (int i = 0; i < kReaders; ++i)
    readers.push_back(attach(w));
  struct Tally {
    std::uint64_t got = 0, bad = 0, out_of_order = 0, wrong_index = 0;
  };
  std::vector<Tally> tallies(kReaders);
  std::vector<std::thread> threads;
  for (int i = 0; i < kReaders; ++i) {
    threads.emplace_back([&, i] {
      ShmReader& r = readers[static_cast<std::size_t>(i)];
      Tally& t = tallies[static_cast<std::size_t>(i)];
      std::uint64_t last = 0;
      bool any = false;
      for (;;) {
        const auto f = (i % 2 == 0) ? r.wait_next(1000) : r.next();
        if (!f) {
          if (r.ended()) break;
          continue;
        }
        ++t.got;
        if (i == kReaders - 1 && t.got % 64 == 0)
          std::this_thread::sleep_for(std::chrono::microseconds(20));
        if (!ring_test_intact(*f)) ++t.bad;
        if (any && f->seq <= last) ++t.out_of_order;
        if (f->seq + 1 != r.position()) ++t.wrong_index;
        last = f->seq;
        any = true;
      }
    });
  }
  for (std::uint64_t s = 0; s < kRecords; ++s) {
    ASSERT_TRUE(w.write(ring_test_frame(s)));
    if (s % 8 == 7) w.wake();
  }
  w.end();
  for (auto& t : threads)
    t.join();
  for (int i = 0; i < kReaders; ++i) {
    const Tally& t = tallies[static_cast<std::size_t>(i)];
    const ShmReader& r = readers[static_cast<std::size_t>(i)];
    EXPECT_EQ(t.bad, 0u) << "reader " << i;
    EXPECT_EQ(t.out_of_order, 0u) << "reader " << i;
    EXPECT_EQ(t.wrong_index, 0u) << "reader " << i;
    EXPECT_GT(t.got, 0u) << "reader " << i;
    EXPECT_EQ(t.got + r.missed(), kRecords) << "reader " << i;
    RecordProperty("missed_by_reader_" + std::to_string(i), std::to_string(r.missed()));
  }
}

// The same reading (detail::RingCursor, what ShmReader does) on the writer's own mapping, so
// that ThreadSanitizer, which knows memory by its address, sees the writer's stores and the
// readers' loads of the same words: with the frame stored without atomics it reports the race;
// as written it is clean. Slow readers again, so that copies are overwritten under them.
TEST(ShmRingStress, ReadersOnTheWritersMappingAreRaceFree) {
  constexpr std::uint64_t kRecords = 100'000;
  constexpr int kReaders = 3;
  ShmRingWriter w(kQuatFrame, 32);
  const std::uint8_t* base = w.mapping();
  std::atomic<bool> done{false};
  std::vector<std::uint64_t> got(kReaders), bad(kReaders), missed(kReaders);
  std::vector<std::thread> threads;
  for (int i = 0; i < kReaders; ++i) {
    threads.emplace_back([&, i] {
      detail::RingCursor cursor;
      std::vector<std::uint8_t> buf(kQuatFrame);
      const auto k = static_cast<std::size_t>(i);
      for (;;) {
        const bool last_look = done.load();
        while (const auto bytes = cursor.next_bytes(base, w.geometry(), buf)) {
          const auto f = decode_frame(*bytes);
          if (!f || !ring_test_intact(*f) || f->seq + 1 != cursor.next) ++bad[k];
          if (++got[k] % 32 == 0 && i > 0)
            std::this_thread::sleep_for(std::chrono::microseconds(10 * i));
        }
        if (last_look) break;
      }
      missed[k] = cursor.missed;
    });
  }
  for (std::uint64_t s = 0; s < kRecords; ++s)
    ASSERT_TRUE(w.write(ring_test_frame(s)));
  done = true;
  for (auto& t : threads)
    t.join();
  for (std::size_t i = 0; i < kReaders; ++i) {
    EXPECT_EQ(bad[i], 0u) << "reader " << i;
    EXPECT_EQ(got[i] + missed[i], kRecords) << "reader " << i;
  }
}

// A reader process killed by SIGKILL in the middle of its reads: the writer (who never waits
// for readers) goes on, and another reader still gets every record intact.
TEST(ShmRingStress, AReaderProcessKilledMidReadLeavesWriterAndOthersAlone) {
  ShmRingWriter w(kQuatFrame, 256);
  ShmReader survivor = attach(w);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ShmReader r = attach(w);
    const char c = 'r';
    if (::write(ready[1], &c, 1) != 1) std::_Exit(2);
    for (;;)
      static_cast<void>(r.wait_next(1000));  // reads until it is killed
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ::close(ready[0]);
  ::close(ready[1]);
  std::uint64_t s = 0;
  std::uint64_t got = 0;
  const auto write_some = [&](int n) {
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE(w.write(ring_test_frame(s++)));
      w.wake();
      while (const auto f = survivor.next()) {
        EXPECT_TRUE(ring_test_intact(*f));
        ++got;
      }
    }
  };
  write_some(5000);
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  write_some(5000);
  EXPECT_EQ(got, 10'000u);
  EXPECT_EQ(survivor.missed(), 0u);
}

}  // namespace
}  // namespace quatd::client
