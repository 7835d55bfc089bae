#include "core/model/internal/flood_fill.h"

#include <bit>

namespace covplan::internal {
namespace {

struct Seed {
  uint32_t j, k;
  int32_t i;
};

// Index of the first set bit of words[] at or after bit `from`, or `end` if none before it.
int NextSet(const uint64_t* stop_a, const uint64_t* stop_b, int from, int end) {
  for (int w = from / 64; w * 64 < end; ++w) {
    uint64_t bits = stop_a[w] | stop_b[w];
    if (w == from / 64) bits &= ~uint64_t{0} << (from % 64);
    if (bits != 0) return std::min(end, w * 64 + std::countr_zero(bits));
  }
  return end;
}

// Index of the last set bit at or before bit `from`, or -1 if none.
int PrevSet(const uint64_t* stop_a, const uint64_t* stop_b, int from) {
  for (int w = from / 64; w >= 0; --w) {
    uint64_t bits = stop_a[w] | stop_b[w];
    if (w == from / 64 && from % 64 != 63) bits &= (uint64_t{1} << (from % 64 + 1)) - 1;
    if (bits != 0) return w * 64 + 63 - std::countl_zero(bits);
  }
  return -1;
}

void SetRange(uint64_t* words, int l, int r) {  // bits l..r inclusive
  for (int w = l / 64; w <= r / 64; ++w) {
    const int lo = w == l / 64 ? l % 64 : 0, hi = w == r / 64 ? r % 64 : 63;
    const uint64_t mask =
        (hi == 63 ? ~uint64_t{0} : (uint64_t{1} << (hi + 1)) - 1) & (~uint64_t{0} << lo);
    words[w] |= mask;
  }
}

}  // namespace

VoxelBits FloodFill(const VoxelBits& blocked, const std::vector<Eigen::Vector3i>& seeds) {
  const Eigen::Vector3i dims = blocked.dims();
  VoxelBits out(dims);
  std::vector<Seed> stack;
  for (const auto& s : seeds) {
    if ((s.array() >= 0).all() && (s.array() < dims.array()).all()) {
      stack.push_back({static_cast<uint32_t>(s.y()), static_cast<uint32_t>(s.z()), s.x()});
    }
  }
  const int nx = dims.x();
  while (!stack.empty()) {
    const Seed s = stack.back();
    stack.pop_back();
    const size_t row = out.Row(s.j, s.k);
    const uint64_t* b = blocked.row_words(row);
    uint64_t* o = out.row_words(row);
    if (((b[s.i / 64] | o[s.i / 64]) >> (s.i % 64)) & 1) continue;
    // The free run around the seed.
    const int l = PrevSet(b, o, s.i) + 1;
    const int r = NextSet(b, o, s.i, nx) - 1;
    SetRange(o, l, r);
    // One seed per free, unvisited run of each neighbouring row within [l, r].
    const int nb[4][2] = {{static_cast<int>(s.j) - 1, static_cast<int>(s.k)},
                          {static_cast<int>(s.j) + 1, static_cast<int>(s.k)},
                          {static_cast<int>(s.j), static_cast<int>(s.k) - 1},
                          {static_cast<int>(s.j), static_cast<int>(s.k) + 1}};
    for (const auto& [j, k] : nb) {
      if (j < 0 || k < 0 || j >= dims.y() || k >= dims.z()) continue;
      const size_t nrow = out.Row(j, k);
      const uint64_t* nb_blocked = blocked.row_words(nrow);
      const uint64_t* nb_out = out.row_words(nrow);
      int i = l;
      while (i <= r) {
        // Skip stopped voxels, then seed the run that starts here and jump past it.
        if (((nb_blocked[i / 64] | nb_out[i / 64]) >> (i % 64)) & 1) {
          ++i;
          continue;
        }
        stack.push_back({static_cast<uint32_t>(j), static_cast<uint32_t>(k), i});
        i = NextSet(nb_blocked, nb_out, i, r + 1) + 1;
      }
    }
  }
  return out;
}

}  // namespace covplan::internal
