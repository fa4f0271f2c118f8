#include "kernels/param_arena.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace bsac::kernels {
namespace {

TEST(ParamArena, ViewsAreAlignedAndDisjoint) {
  ParamArena arena;
  const int w = arena.Add("layer0/weight", {5, 3});
  const int b = arena.Add("layer0/bias", {5});
  arena.Allocate();
  EXPECT_EQ(arena.views()[w].size, 15);
  EXPECT_EQ(arena.views()[b].offset, 16);  // 15 rounded up to 64 bytes
  EXPECT_EQ(arena.size(), 32);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(arena.Param(b)) % 64, 0u);
  EXPECT_EQ(arena.Find("layer0/bias"), b);
  for (int64_t i = 0; i < arena.size(); ++i) ASSERT_EQ(arena.data()[i], 0.0f);
  arena.Param(w)[14] = 1.0f;
  EXPECT_EQ(arena.Param(b)[0], 0.0f);
}

// Arenas of 256 KB or more start on a 2 MB boundary (for transparent huge pages) and are zero
// throughout; small ones keep 64-byte alignment only.
TEST(ParamArena, LargeArenasStartOnHugePageBoundaries) {
  ParamArena big, small;
  const int w = big.Add("layer/weight", {256, 256});
  big.Add("layer/bias", {256});
  small.Add("w", {3});
  big.Allocate();
  small.Allocate();
  EXPECT_EQ(reinterpret_cast<uintptr_t>(big.data()) % (uintptr_t{2} << 20), 0u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(big.grad()) % (uintptr_t{2} << 20), 0u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(small.data()) % 64, 0u);
  for (int64_t i = 0; i < big.size(); ++i) {
    ASSERT_EQ(big.data()[i], 0.0f);
    ASSERT_EQ(big.grad()[i], 0.0f);
  }
  big.Param(w)[256 * 256 - 1] = 3.0f;
  EXPECT_EQ(big.data()[256 * 256 - 1], 3.0f);
}

TEST(ParamArena, RejectsBadDeclarations) {
  ParamArena arena;
  arena.Add("a", {2});
  EXPECT_THROW(arena.Add("a", {3}), std::invalid_argument);
  EXPECT_THROW(arena.Add("z", {0, 2}), std::invalid_argument);
  arena.Allocate();
  EXPECT_THROW(arena.Add("b", {1}), std::logic_error);
  EXPECT_THROW(arena.Find("nope"), std::out_of_range);
}

TEST(ParamArena, CopyValuesRequiresSameLayout) {
  ParamArena a, b, c;
  a.Add("w", {4});
  b.Add("w", {4});
  c.Add("w", {40});
  a.Allocate();
  b.Allocate();
  c.Allocate();
  a.data()[3] = 2.5f;
  b.CopyValuesFrom(a);
  EXPECT_EQ(b.data()[3], 2.5f);
  EXPECT_THROW(c.CopyValuesFrom(a), std::invalid_argument);
}

TEST(ParamArena, GenerationChangesAtEveryWriteAccessAndOnlyThen) {
  ParamArena a, b;
  a.Add("w", {4});
  b.Add("w", {4});
  const uint64_t declared = a.generation();
  a.Allocate();
  b.Allocate();
  EXPECT_NE(a.generation(), declared);
  EXPECT_NE(a.generation(), b.generation());
  const ParamArena& ca = a;
  uint64_t g = a.generation();
  // Reading leaves it, and so do the gradients, read or written.
  EXPECT_EQ(ca.data()[0], 0.0f);
  EXPECT_EQ(ca.Param(0)[1], 0.0f);
  (void)ca.grad();
  a.grad()[0] = 1.0f;
  a.Grad(0)[1] = 1.0f;
  a.ZeroGrad();
  EXPECT_EQ(a.generation(), g);
  // Each way of writing changes it, to a value no arena had.
  std::vector<uint64_t> seen{g, b.generation()};
  const auto changed = [&] {
    const uint64_t now = a.generation();
    for (uint64_t old : seen) {
      if (now == old) return false;
    }
    seen.push_back(now);
    return true;
  };
  a.data()[0] = 1.0f;
  EXPECT_TRUE(changed());
  a.Param(0)[1] = 2.0f;
  EXPECT_TRUE(changed());
  a.CopyValuesFrom(b);
  EXPECT_TRUE(changed());
  // A move gives both sides new generations.
  ParamArena moved(std::move(a));
  for (const uint64_t now : {moved.generation(), a.generation()}) {
    EXPECT_TRUE(std::find(seen.begin(), seen.end(), now) == seen.end());
    seen.push_back(now);
  }
  b = std::move(moved);
  for (const uint64_t now : {b.generation(), moved.generation()}) {
    EXPECT_TRUE(std::find(seen.begin(), seen.end(), now) == seen.end());
    seen.push_back(now);
  }
}

}  // namespace
}  // namespace bsac::kernels
