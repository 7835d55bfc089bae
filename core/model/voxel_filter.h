// Voxel filter of the target points (paper §III-A, leaf 0.1 m): one point per occupied voxel,
// the sample nearest the voxel centre, so every kept target is a real surface point. The rule is
// PCL's UniformSampling: voxels of floor(p / leaf); a voxel keeps its first sample unless a later
// one is strictly nearer the voxel centre. PCL's VoxelGrid (the original's choice) keeps the
// centroid instead, which floats off the surface at edges and corners.
//
// Streaming: samples come one at a time and only each voxel's current best is held (a hash-map
// slot of 56 bytes and a control byte: 64-130 bytes a voxel with the table's slack), so the tens of
// millions of samples of a large building never exist at once. PCL's filter needs the whole cloud
// (16 bytes a sample) plus its leaf map and a removed-index list, and its int leaf index overflows
// past 2^31 voxels of bounding box (about 1 km × 1 km × 20 m at 0.1 m).
// tests/unit/model/target_test.cc checks this filter against PCL's.
//
// Contract: Finish() returns the kept samples in the order they were added; the same samples in
// the same order give the same result. Not thread-safe.
#ifndef COVPLAN_CORE_MODEL_VOXEL_FILTER_H_
#define COVPLAN_CORE_MODEL_VOXEL_FILTER_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace covplan {

class VoxelFilterStream {
 public:
  struct Kept {
    Eigen::Vector3f position;
    uint32_t triangle;
    uint64_t sample;  // the sample's number: 0 for the first one added
  };

  explicit VoxelFilterStream(double leaf_m);
  ~VoxelFilterStream();
  VoxelFilterStream(const VoxelFilterStream&) = delete;
  VoxelFilterStream& operator=(const VoxelFilterStream&) = delete;

  // A non-finite position, or one more than 10^15 leaves from the origin, is dropped (it still
  // takes a sample number).
  void Add(const Eigen::Vector3f& position, uint32_t triangle);
  uint64_t added() const { return added_; }
  size_t voxel_count() const;
  // The kept samples, by sample number; the stream is empty afterwards.
  std::vector<Kept> Finish();

 private:
  struct Voxels;
  float leaf_, inverse_leaf_;
  uint64_t added_ = 0;
  std::unique_ptr<Voxels> voxels_;
};

// The indices of the kept points, ascending.
std::vector<uint32_t> VoxelFilter(const std::vector<Eigen::Vector3f>& points, double leaf_m);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_VOXEL_FILTER_H_
