#include "core/model/voxel_filter.h"

#include <algorithm>
#include <cmath>

#include "absl/container/flat_hash_map.h"

namespace covplan {
namespace {

struct VoxelKey {
  int64_t i, j, k;
  bool operator==(const VoxelKey& o) const { return i == o.i && j == o.j && k == o.k; }
  template <typename H>
  friend H AbslHashValue(H h, const VoxelKey& v) {
    return H::combine(std::move(h), v.i, v.j, v.k);
  }
};

struct Best {
  VoxelFilterStream::Kept kept;
  float distance2;  // to the voxel centre, as PCL computes it
};

}  // namespace

struct VoxelFilterStream::Voxels {
  absl::flat_hash_map<VoxelKey, Best> map;
};

VoxelFilterStream::VoxelFilterStream(double leaf_m)
    : leaf_(static_cast<float>(leaf_m)),
      inverse_leaf_(1.0f / static_cast<float>(leaf_m)),
      voxels_(std::make_unique<Voxels>()) {}

VoxelFilterStream::~VoxelFilterStream() = default;

size_t VoxelFilterStream::voxel_count() const { return voxels_->map.size(); }

void VoxelFilterStream::Add(const Eigen::Vector3f& p, uint32_t triangle) {
  const uint64_t sample = added_++;
  if (!p.allFinite()) return;
  // PCL's arithmetic (uniform_sampling.hpp): float voxel coordinates, the centre in float, and
  // the squared distance of the homogeneous points (x, y, z, 1) to (centre, 0).
  const Eigen::Vector3f q = p * inverse_leaf_;
  if (q.cwiseAbs().maxCoeff() > 1e15f) return;  // the int64 voxel coordinates stay defined
  const VoxelKey key{static_cast<int64_t>(std::floor(q.x())),
                     static_cast<int64_t>(std::floor(q.y())),
                     static_cast<int64_t>(std::floor(q.z()))};
  const Eigen::Vector4f centre((static_cast<float>(key.i) + 0.5f) * leaf_,
                               (static_cast<float>(key.j) + 0.5f) * leaf_,
                               (static_cast<float>(key.k) + 0.5f) * leaf_, 0.0f);
  const float d2 = (Eigen::Vector4f(p.x(), p.y(), p.z(), 1.0f) - centre).squaredNorm();
  auto [it, inserted] = voxels_->map.try_emplace(key, Best{{p, triangle, sample}, d2});
  if (!inserted && d2 < it->second.distance2) it->second = Best{{p, triangle, sample}, d2};
}

std::vector<VoxelFilterStream::Kept> VoxelFilterStream::Finish() {
  std::vector<Kept> kept;
  kept.reserve(voxels_->map.size());
  for (const auto& [key, best] : voxels_->map) kept.push_back(best.kept);
  voxels_ = std::make_unique<Voxels>();
  std::sort(kept.begin(), kept.end(),
            [](const Kept& a, const Kept& b) { return a.sample < b.sample; });
  return kept;
}

std::vector<uint32_t> VoxelFilter(const std::vector<Eigen::Vector3f>& points, double leaf_m) {
  VoxelFilterStream stream(leaf_m);
  for (const Eigen::Vector3f& p : points) stream.Add(p, 0);
  std::vector<uint32_t> indices;
  for (const auto& k : stream.Finish()) indices.push_back(static_cast<uint32_t>(k.sample));
  return indices;
}

}  // namespace covplan
