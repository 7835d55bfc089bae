// DistanceField: a narrow-band signed distance field with gradients (paper §III-A, "SDF",
// voxel 0.05 m), used by the back-face visibility test (paper §III-C).
//
// Storage: sparse 8³-voxel blocks allocated only near surfaces (|d| <= truncation), values
// quantised to int16 in units of truncation / 32767 (error < 5 µm at 0.15 m). Voxel (i, j, k)
// has its centre at origin + (i + 0.5, j + 0.5, k + 0.5) * voxel. Positive = free space,
// negative = inside solid or in space closed off from everything reachable.
// Queries are trilinear; the gradient is that of the trilinear interpolant.
#ifndef COVPLAN_CORE_MODEL_DISTANCE_FIELD_H_
#define COVPLAN_CORE_MODEL_DISTANCE_FIELD_H_

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/status/statusor.h"

namespace covplan {

class DistanceField {
 public:
  static constexpr int kBlock = 8;
  static constexpr int16_t kUnknown = INT16_MIN;

  DistanceField() = default;
  DistanceField(const Eigen::Vector3d& origin, double voxel_m, const Eigen::Vector3i& dims,
                double truncation_m);

  // Signed distance at p; false when p is not inside the band (a corner is unknown).
  bool Distance(const Eigen::Vector3f& p, float* distance) const;
  bool DistanceAndGradient(const Eigen::Vector3f& p, float* distance,
                           Eigen::Vector3f* gradient) const;

  // Voxel access; Get returns false for voxels outside the band.
  bool Get(int i, int j, int k, float* distance) const;
  void Set(int i, int j, int k, float distance);  // allocates the block; clamps to truncation

  // Builder access: the block's kBlock³ quantised values (x fastest), allocated (all unknown)
  // on first use. The pointer is valid until the next block is allocated.
  int16_t* MutableBlock(int bi, int bj, int bk);
  int16_t Quantise(double distance) const;
  // Moves the other field's blocks (which must not exist here) into this one.
  void AdoptBlocks(DistanceField&& other);
  // Room for this many blocks in all, so adopting them does not grow the storage by doubling.
  void ReserveBlocks(size_t blocks);
  // Gives back the storage's unused capacity.
  void ShrinkToFit();
  // Orders blocks by key, so equal fields serialise to equal bytes however they were built;
  // in place (a block of scratch).
  void SortBlocks();
  // Flips the sign of every known voxel where pred(i, j, k) holds, in place.
  template <typename F>
  void NegateWhere(F&& pred);

  const Eigen::Vector3d& origin() const { return origin_; }
  double voxel_m() const { return voxel_m_; }
  double truncation_m() const { return truncation_m_; }
  const Eigen::Vector3i& dims() const { return dims_; }
  size_t block_count() const { return block_keys_.size(); }
  size_t band_voxel_count() const;
  bool InGrid(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < dims_.x() && j < dims_.y() && k < dims_.z();
  }
  // Visits every known voxel (i, j, k, signed distance); f may change the value through Set.
  template <typename F>
  void ForEachKnown(F&& f) const;

  std::string Serialize() const;
  static absl::StatusOr<DistanceField> Deserialize(const std::string& bytes);

  bool operator==(const DistanceField& other) const;

 private:
  static uint64_t BlockKey(int bi, int bj, int bk) {
    return static_cast<uint64_t>(bi) | (static_cast<uint64_t>(bj) << 21) |
           (static_cast<uint64_t>(bk) << 42);
  }
  const int16_t* Block(uint64_t key) const;
  float Dequantise(int16_t q) const { return static_cast<float>(q * quantum_); }

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double voxel_m_ = 0.05;
  double truncation_m_ = 0.15;
  double quantum_ = 0.15 / 32767.0;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::unordered_map<uint64_t, uint32_t> block_index_;
  std::vector<uint64_t> block_keys_;  // in allocation order
  std::vector<int16_t> values_;       // kBlock³ per block
};

template <typename F>
void DistanceField::NegateWhere(F&& pred) {
  constexpr int B = kBlock;
  for (size_t b = 0; b < block_keys_.size(); ++b) {
    const uint64_t key = block_keys_[b];
    const int bi = static_cast<int>(key & 0x1FFFFF), bj = static_cast<int>((key >> 21) & 0x1FFFFF),
              bk = static_cast<int>(key >> 42);
    int16_t* block = &values_[b * B * B * B];
    for (int z = 0; z < B; ++z) {
      for (int y = 0; y < B; ++y) {
        for (int x = 0; x < B; ++x) {
          int16_t& q = block[(z * B + y) * B + x];
          // Quantise is odd (lround rounds halves away from zero): -q is Quantise(-d).
          if (q != kUnknown && pred(bi * B + x, bj * B + y, bk * B + z))
            q = static_cast<int16_t>(-q);
        }
      }
    }
  }
}

template <typename F>
void DistanceField::ForEachKnown(F&& f) const {
  constexpr int B = kBlock;
  for (size_t b = 0; b < block_keys_.size(); ++b) {
    const uint64_t key = block_keys_[b];
    const int bi = static_cast<int>(key & 0x1FFFFF), bj = static_cast<int>((key >> 21) & 0x1FFFFF),
              bk = static_cast<int>(key >> 42);
    const int16_t* block = &values_[b * B * B * B];
    for (int z = 0; z < B; ++z) {
      for (int y = 0; y < B; ++y) {
        for (int x = 0; x < B; ++x) {
          const int16_t q = block[(z * B + y) * B + x];
          if (q != kUnknown) f(bi * B + x, bj * B + y, bk * B + z, Dequantise(q));
        }
      }
    }
  }
}

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_DISTANCE_FIELD_H_
