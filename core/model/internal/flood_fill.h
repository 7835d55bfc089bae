// 6-connected flood fill of a voxel grid by scanlines over bit rows: a row (fixed y, z) is a
// run of 64-bit words, so finding where a free run ends and marking it are word operations,
// not one queue entry per voxel (the distance field floods grids of 10^8-10^9 voxels).
#ifndef COVPLAN_CORE_MODEL_INTERNAL_FLOOD_FILL_H_
#define COVPLAN_CORE_MODEL_INTERNAL_FLOOD_FILL_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace covplan::internal {

// Bits of a dims.x() x dims.y() x dims.z() grid, one row of words per (y, z).
class VoxelBits {
 public:
  explicit VoxelBits(const Eigen::Vector3i& dims)
      : dims_(dims),
        words_per_row_((static_cast<size_t>(dims.x()) + 63) / 64),
        bits_(words_per_row_ * dims.y() * dims.z(), 0) {}

  size_t Row(int j, int k) const { return static_cast<size_t>(k) * dims_.y() + j; }
  bool Get(int i, int j, int k) const {
    return (bits_[Row(j, k) * words_per_row_ + i / 64] >> (i % 64)) & 1;
  }
  void Set(int i, int j, int k) {
    bits_[Row(j, k) * words_per_row_ + i / 64] |= uint64_t{1} << (i % 64);
  }
  const Eigen::Vector3i& dims() const { return dims_; }
  size_t words_per_row() const { return words_per_row_; }
  uint64_t* row_words(size_t row) { return &bits_[row * words_per_row_]; }
  const uint64_t* row_words(size_t row) const { return &bits_[row * words_per_row_]; }

 private:
  Eigen::Vector3i dims_;
  size_t words_per_row_;
  std::vector<uint64_t> bits_;
};

// Every voxel 6-connected to a seed through voxels that are not blocked (blocked seeds are
// ignored).
VoxelBits FloodFill(const VoxelBits& blocked, const std::vector<Eigen::Vector3i>& seeds);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_FLOOD_FILL_H_
