// Voxel filter of the target points (paper §III-A, leaf 0.1 m): one point per occupied voxel,
// the sample nearest the voxel centre (PCL UniformSampling), so every kept target is a real
// surface point. PCL's VoxelGrid (the original's choice) keeps the centroid instead, which
// floats off the surface at edges and corners.
//
// Contract: returns the indices of the kept points, ascending; deterministic.
// PCL headers are heavy; they are included by voxel_filter.cc only.
#ifndef COVPLAN_CORE_MODEL_VOXEL_FILTER_H_
#define COVPLAN_CORE_MODEL_VOXEL_FILTER_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace covplan {

std::vector<uint32_t> VoxelFilter(const std::vector<Eigen::Vector3f>& points, double leaf_m);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_VOXEL_FILTER_H_
