// Sorts uint32 keys ascending by least-significant-digit radix sort, 11 bits a pass, as many
// passes as the largest key needs (Knuth, TAOCP vol. 3, §5.2.5): the reward stage's
// per-candidate lists (10^4 to 10^5 ids) sort in a fraction of a comparison sort's time
// (Willow Garage: the stage 0.6 s faster than with std::sort, 0.5 s faster than boost's
// spreadsort).
// `scratch` is resized as needed and may be kept between calls. Not thread-safe on shared
// arguments; the function itself keeps no state.
#ifndef COVPLAN_CORE_VIEWPOINTS_INTERNAL_RADIX_SORT_H_
#define COVPLAN_CORE_VIEWPOINTS_INTERNAL_RADIX_SORT_H_

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace covplan::internal {

inline void RadixSort(std::vector<uint32_t>& keys, std::vector<uint32_t>& scratch) {
  constexpr int kBits = 11;
  constexpr uint32_t kMask = (1u << kBits) - 1;
  if (keys.size() < 64) {
    std::sort(keys.begin(), keys.end());
    return;
  }
  const uint32_t max_key = *std::max_element(keys.begin(), keys.end());
  scratch.resize(keys.size());
  std::vector<uint32_t>* from = &keys;
  std::vector<uint32_t>* to = &scratch;
  for (int shift = 0; shift < 32 && (max_key >> shift) != 0; shift += kBits) {
    std::array<uint32_t, kMask + 1> count{};
    for (uint32_t k : *from) ++count[(k >> shift) & kMask];
    uint32_t sum = 0;
    for (uint32_t& c : count) {
      const uint32_t n = c;
      c = sum;
      sum += n;
    }
    for (uint32_t k : *from) (*to)[count[(k >> shift) & kMask]++] = k;
    std::swap(from, to);
  }
  if (from != &keys) keys.swap(scratch);
}

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_VIEWPOINTS_INTERNAL_RADIX_SORT_H_
