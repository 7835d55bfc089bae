// PCL's UniformSampling over a point list: the reference the streaming voxel filter
// (core/model/voxel_filter.h) is checked against. PCL headers are slow to compile and need PCL's
// definitions, so only pcl_uniform_sampling.cc includes them.
#ifndef COVPLAN_TESTS_SUPPORT_PCL_UNIFORM_SAMPLING_H_
#define COVPLAN_TESTS_SUPPORT_PCL_UNIFORM_SAMPLING_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace covplan::testing_util {

// The indices of the points PCL keeps with a leaf (radius) of leaf_m, ascending.
std::vector<uint32_t> PclUniformSampling(const std::vector<Eigen::Vector3f>& points, double leaf_m);

}  // namespace covplan::testing_util

#endif  // COVPLAN_TESTS_SUPPORT_PCL_UNIFORM_SAMPLING_H_
