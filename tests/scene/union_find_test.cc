#include "mapper/scene/union_find.h"

#include <gtest/gtest.h>

namespace deepaat {
namespace {

TEST(UnionFind, JoinsSetsWithTheSmallestIdAsRootWhateverTheOrder) {
  UnionFind sets(8);
  for (uint32_t x = 0; x < 8; ++x) EXPECT_TRUE(sets.IsRoot(x));
  sets.Union(7, 5);
  sets.Union(5, 3);
  sets.Union(6, 2);
  sets.Union(3, 3);  // no-op
  EXPECT_EQ(sets.Find(7), 3u);
  EXPECT_EQ(sets.Find(5), 3u);
  EXPECT_EQ(sets.Find(6), 2u);
  EXPECT_EQ(sets.Find(0), 0u);
  sets.Union(7, 6);  // two sets: the smaller root wins
  for (uint32_t x : {2u, 3u, 5u, 6u, 7u}) EXPECT_EQ(sets.Find(x), 2u) << x;
  EXPECT_FALSE(sets.IsRoot(3));

  // The caller may choose the root instead.
  sets.Link(4, sets.Find(7));
  EXPECT_EQ(sets.Find(2), 4u);
  sets.Reset(3);
  for (uint32_t x = 0; x < 3; ++x) EXPECT_EQ(sets.Find(x), x);
}

}  // namespace
}  // namespace deepaat
