#include "vrl/viewer/seqlock.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace vrl::viewer {
namespace {

struct Pair {
  std::int64_t a;
  double b;  // always 2a: a torn read would break it
  std::int64_t c;
};

TEST(SeqSlot, ReaderNeverSeesATornValue) {
  SeqSlot<Pair> slot;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (std::int64_t i = 1; !stop.load(); ++i) slot.write({i, 2.0 * static_cast<double>(i), -i});
  });
  int good = 0;
  // 200000 reads at least, and on until some succeed or 10 s pass: on a loaded machine the
  // writer can be preempted mid-write (the slot then reads as busy) for all of a fixed count
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (int k = 0; k < 200000 || (good == 0 && std::chrono::steady_clock::now() < until); ++k) {
    Pair p{};
    if (slot.read(p)) {
      ASSERT_EQ(p.b, 2.0 * static_cast<double>(p.a));
      ASSERT_EQ(p.c, -p.a);
      ++good;
    }
  }
  stop.store(true);
  writer.join();
  EXPECT_GT(good, 0);
}

TEST(Ring, ReadsConsecutiveValuesAndCountsTheLostOnes) {
  Ring<Pair> ring(64);
  std::vector<Pair> out;
  EXPECT_EQ(ring.read_since(0, 100, out), 0U);
  for (std::int64_t i = 0; i < 10; ++i) ring.push({i, 2.0 * static_cast<double>(i), -i});
  std::uint64_t skipped = 99;
  EXPECT_EQ(ring.read_since(0, 100, out, &skipped), 10U);
  EXPECT_EQ(out.size(), 10U);
  EXPECT_EQ(skipped, 0U);
  // past capacity the oldest are gone, and a read asks for the newest `max` at most
  for (std::int64_t i = 10; i < 200; ++i) ring.push({i, 2.0 * static_cast<double>(i), -i});
  out.clear();
  EXPECT_EQ(ring.read_since(10, 16, out, &skipped), 200U);
  ASSERT_EQ(out.size(), 16U);
  EXPECT_EQ(out.front().a, 184);
  EXPECT_EQ(out.back().a, 199);
  EXPECT_EQ(skipped, 174U);
}

TEST(Ring, ConcurrentReaderGetsAnIncreasingRunOfIntactValues) {
  Ring<Pair> ring(128);
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (std::int64_t i = 0; !stop.load(); ++i) ring.push({i, 2.0 * static_cast<double>(i), -i});
  });
  std::uint64_t next = 0;
  std::int64_t last = -1;
  std::vector<Pair> out;
  // bounded by time, not by reads: on a loaded machine the writer may not run for a while
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (last < 200000 && std::chrono::steady_clock::now() < deadline) {
    out.clear();
    next = ring.read_since(next, 64, out);
    for (const auto& p : out) {
      ASSERT_EQ(p.b, 2.0 * static_cast<double>(p.a));
      ASSERT_GT(p.a, last);
      last = p.a;
    }
    // values in one read are consecutive
    for (std::size_t i = 1; i < out.size(); ++i) ASSERT_EQ(out[i].a, out[i - 1].a + 1);
  }
  stop.store(true);
  writer.join();
  EXPECT_GT(last, 0);
}

TEST(AppendLog, KeepsUpToCapacityAndResets) {
  AppendLog<Pair> log(3);
  for (std::int64_t i = 0; i < 5; ++i) log.append({i, 0.0, 0});
  EXPECT_EQ(log.size(), 3U);
  std::vector<Pair> out;
  std::uint64_t gen = 99;
  ASSERT_TRUE(log.read(1, 10, out, gen));
  EXPECT_EQ(gen, 0U);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[1].a, 2);
  log.reset();
  EXPECT_EQ(log.size(), 0U);
  EXPECT_EQ(log.generation(), 1U);
  log.append({7, 0.0, 0});
  out.clear();
  ASSERT_TRUE(log.read(0, 10, out, gen));
  EXPECT_EQ(gen, 1U);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].a, 7);
}

}  // namespace
}  // namespace vrl::viewer
