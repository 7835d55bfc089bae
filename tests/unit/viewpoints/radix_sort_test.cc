// RadixSort sorts like std::sort, for short and long lists, small and large keys.
#include "core/viewpoints/internal/radix_sort.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace covplan::internal {
namespace {

TEST(RadixSort, SortsLikeStdSort) {
  std::mt19937 rng(3);
  std::vector<uint32_t> scratch;
  for (size_t n : {0, 1, 5, 63, 64, 65, 1000, 40000}) {
    for (uint32_t max_key : {1u, 2047u, 2048u, 1u << 22, 0xFFFFFFFFu}) {
      std::vector<uint32_t> keys(n);
      for (auto& k : keys) k = std::uniform_int_distribution<uint32_t>(0, max_key)(rng);
      std::vector<uint32_t> expected = keys;
      std::sort(expected.begin(), expected.end());
      RadixSort(keys, scratch);
      EXPECT_EQ(keys, expected) << n << " keys up to " << max_key;
    }
  }
}

}  // namespace
}  // namespace covplan::internal
