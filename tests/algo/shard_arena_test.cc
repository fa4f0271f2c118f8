#include "algo/shard_arena.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace bsac::algo {
namespace {

// Feeds the governor a time per call from `seconds(threads)` and returns its choices, one per
// period.
std::vector<int> Choices(ThreadGovernor& g, int periods, int64_t period,
                         double (*seconds)(int threads)) {
  std::vector<int> out;
  for (int p = 0; p < periods; ++p) {
    for (int64_t c = 0; c < period; ++c) g.Record(seconds(g.Next()));
    out.push_back(g.chosen());
  }
  return out;
}

TEST(ThreadGovernor, ProbesTheOtherCountInTheLastWindowOfEachPeriod) {
  ThreadGovernor g(2, 16, 2);
  std::vector<int> next;
  for (int c = 0; c < 16; ++c) {
    next.push_back(g.Next());
    g.Record(1.0);  // equal times: no switch
  }
  EXPECT_EQ(next, (std::vector<int>{2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1}));
  EXPECT_EQ(g.chosen(), 2);
}

TEST(ThreadGovernor, KeepsTheFasterCountAndComesBack) {
  ThreadGovernor g(2, 16, 2);
  // One thread twice as fast (a busy machine): switches to 1 after the first period, stays.
  EXPECT_EQ(Choices(g, 3, 16, [](int t) { return t == 1 ? 1.0 : 2.0; }),
            (std::vector<int>{1, 1, 1}));
  EXPECT_EQ(g.switches(), 1);
  // The other process ends: two threads are faster again, and the probe finds it.
  EXPECT_EQ(Choices(g, 2, 16, [](int t) { return t == 1 ? 2.0 : 1.0; }),
            (std::vector<int>{2, 2}));
  EXPECT_EQ(g.switches(), 2);
  // Within 5%: no switch.
  EXPECT_EQ(Choices(g, 2, 16, [](int t) { return t == 1 ? 0.97 : 1.0; }),
            (std::vector<int>{2, 2}));
}

TEST(ThreadGovernor, OneThreadHasNothingToChoose) {
  ThreadGovernor g(1, 16, 2);
  for (int c = 0; c < 40; ++c) {
    EXPECT_EQ(g.Next(), 1);
    g.Record(1.0);
  }
}

TEST(ShardArena, AdaptiveArenaRunsEveryIndexOnceOnEitherCount) {
  ShardArena arena(2, true, 8, 2);
  EXPECT_EQ(arena.threads(), 2);
  for (int call = 0; call < 40; ++call) {
    std::vector<std::atomic<int>> hits(7);
    arena.ForEach(7, [&](int i) { hits[i].fetch_add(1); });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
    std::vector<std::atomic<int>> elems(100000);
    arena.Ranges(100000, [&](int64_t b, int64_t e) {
      for (int64_t i = b; i < e; ++i) elems[i].fetch_add(1);
    });
    for (const auto& h : elems) ASSERT_EQ(h.load(), 1);
  }
}

// Runs ForEachSlot(count) and checks that slots [0, count) ran once each and no other slot ran.
void ExpectEverySlotOnce(ShardArena& arena, int count) {
  std::vector<std::atomic<int>> hits(arena.threads());
  arena.ForEachSlot(count, [&](int slot) {
    ASSERT_GE(slot, 0);
    ASSERT_LT(slot, arena.threads());
    hits[slot].fetch_add(1);
  });
  for (int s = 0; s < arena.threads(); ++s) EXPECT_EQ(hits[s].load(), s < count ? 1 : 0) << s;
}

// ForEachSlot runs every slot in [0, count) exactly once: on two threads, on one (while the
// governor prefers one: both tasks land on the calling thread and the second must take the
// other slot), and on two of four threads, where a thread's own slot may lie outside the count.
TEST(ShardArena, ForEachSlotRunsEverySlotOnce) {
  for (bool adaptive : {false, true}) {
    ShardArena arena(2, adaptive, 8, 2);
    for (int call = 0; call < 40; ++call) ExpectEverySlotOnce(arena, 2);
  }
  ShardArena four(4, false);
  for (int call = 0; call < 40; ++call) ExpectEverySlotOnce(four, 2);
  ShardArena one(1);
  ExpectEverySlotOnce(one, 1);
  int runs = 0;
  one.ForEachSlot(2, [&](int slot) { runs += slot == 0; });  // clamped to the one thread
  EXPECT_EQ(runs, 1);
  EXPECT_EQ(one.Slot(), 0);
}

}  // namespace
}  // namespace bsac::algo
