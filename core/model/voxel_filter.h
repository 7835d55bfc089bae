// Voxel filter of the target points (paper §III-A, leaf 0.1 m): one point per occupied voxel,
// the sample nearest the voxel centre (PCL UniformSampling), so every kept target is a real
// surface point. PCL's VoxelGrid (the original's choice) keeps the centroid instead, which
// floats off the surface at edges and corners.
//
// Contract: returns a subset of the input in input order; deterministic.
// PCL headers are heavy; they are included by voxel_filter.cc only.
#ifndef COVPLAN_CORE_MODEL_VOXEL_FILTER_H_
#define COVPLAN_CORE_MODEL_VOXEL_FILTER_H_

#include <vector>

#include "core/model/target_set.h"

namespace covplan {

std::vector<TargetPoint> VoxelFilter(const std::vector<TargetPoint>& points, double leaf_m);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_VOXEL_FILTER_H_
