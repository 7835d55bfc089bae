// VisibilitySets: what goes in comes out, in order, and small gaps take one byte each.
#include "core/viewpoints/visibility_sets.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <random>
#include <vector>

namespace covplan {
namespace {

TEST(VisibilitySets, RoundTripsListsOfEverySize) {
  std::mt19937 rng(7);
  std::vector<std::vector<uint32_t>> lists;
  lists.push_back({});             // a candidate that sees nothing
  lists.push_back({0});            // id 0: a gap of 0 from the start
  lists.push_back({0xFFFFFFFFu});  // the largest id: five bytes
  lists.push_back({127, 128, 16383, 16384, 2097151, 2097152, 268435455, 268435456});
  for (int k = 0; k < 50; ++k) {
    std::vector<uint32_t> ids;
    const uint32_t n = std::uniform_int_distribution<uint32_t>(0, 3000)(rng);
    const uint32_t spread = k % 2 == 0 ? 10 : 1u << (k % 31);
    uint32_t id = std::uniform_int_distribution<uint32_t>(0, 1000)(rng);
    for (uint32_t i = 0; i < n && id < 0xF0000000u - spread; ++i) {
      ids.push_back(id);
      id += 1 + std::uniform_int_distribution<uint32_t>(0, spread)(rng);
    }
    lists.push_back(ids);
  }
  const VisibilitySets sets(lists);
  ASSERT_EQ(sets.size(), lists.size());
  EXPECT_EQ(sets.ToLists(), lists);
  size_t pairs = 0;
  for (size_t c = 0; c < lists.size(); ++c) {
    const VisibilitySet s = sets[c];
    ASSERT_EQ(s.size(), lists[c].size()) << c;
    EXPECT_EQ(s.empty(), lists[c].empty());
    if (!lists[c].empty()) {
      EXPECT_EQ(s.back(), lists[c].back());
    }
    EXPECT_TRUE(std::equal(s.begin(), s.end(), lists[c].begin(), lists[c].end())) << c;
    EXPECT_EQ(static_cast<size_t>(std::distance(s.begin(), s.end())), lists[c].size());
    pairs += lists[c].size();
  }
  EXPECT_EQ(sets.pair_count(), pairs);
  // Iterating over the candidates gives each set once, in order.
  size_t c = 0;
  for (const VisibilitySet s : sets) EXPECT_EQ(s.ToVector(), lists[c++]);
  EXPECT_EQ(c, lists.size());
}

TEST(VisibilitySets, NeighbouringIdsTakeOneByteEach) {
  std::vector<uint32_t> ids;
  for (uint32_t id = 5000; id < 105000; id += 1 + id % 3) ids.push_back(id);
  VisibilitySets sets(2);
  sets.Assign(1, ids);
  EXPECT_EQ(sets[0].size(), 0u);
  EXPECT_EQ(sets[1].ToVector(), ids);
  // The first id (5000) takes two bytes, every gap (1 to 3) one.
  EXPECT_EQ(sets.byte_count(), ids.size() + 1);
  // Assign replaces a set.
  sets.Assign(1, {3, 4});
  EXPECT_EQ(sets[1].ToVector(), (std::vector<uint32_t>{3, 4}));
  EXPECT_EQ(sets.byte_count(), 2u);
}

TEST(VisibilitySets, SeenMarksTheTargetsSomeCandidateSees) {
  const VisibilitySets sets(std::vector<std::vector<uint32_t>>{{1, 3}, {}, {3, 6}});
  EXPECT_EQ(sets.Seen(8), (std::vector<char>{0, 1, 0, 1, 0, 0, 1, 0}));
  EXPECT_EQ(VisibilitySets(2).Seen(3), (std::vector<char>{0, 0, 0}));
}

TEST(VisibilitySets, SetsWorkWithStandardAlgorithms) {
  const VisibilitySets sets(std::vector<std::vector<uint32_t>>{{1, 3, 5, 700, 900}, {3, 700, 800}});
  std::vector<uint32_t> both;
  std::set_intersection(sets[0].begin(), sets[0].end(), sets[1].begin(), sets[1].end(),
                        std::back_inserter(both));
  EXPECT_EQ(both, (std::vector<uint32_t>{3, 700}));
  EXPECT_TRUE(std::binary_search(sets[0].begin(), sets[0].end(), 700u));
  EXPECT_FALSE(std::binary_search(sets[0].begin(), sets[0].end(), 701u));
}

TEST(VisibilitySets, AppendPutsTheOtherSetsBehind) {
  VisibilitySets a(std::vector<std::vector<uint32_t>>{{1, 5}, {}});
  VisibilitySets b(std::vector<std::vector<uint32_t>>{{0, 300, 70000}, {2}});
  a.Append(std::move(b));
  EXPECT_EQ(a.ToLists(), (std::vector<std::vector<uint32_t>>{{1, 5}, {}, {0, 300, 70000}, {2}}));
  EXPECT_EQ(a.pair_count(), 6u);
}

}  // namespace
}  // namespace covplan
