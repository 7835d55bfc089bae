#include "tests/support/pcl_uniform_sampling.h"

#include <pcl/filters/uniform_sampling.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace covplan::testing_util {

std::vector<uint32_t> PclUniformSampling(const std::vector<Eigen::Vector3f>& points,
                                         double leaf_m) {
  if (points.empty()) return {};
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) (*cloud)[i].getVector3fMap() = points[i];
  pcl::UniformSampling<pcl::PointXYZ> filter(/*extract_removed_indices=*/true);
  filter.setInputCloud(cloud);
  filter.setRadiusSearch(leaf_m);
  pcl::PointCloud<pcl::PointXYZ> kept;
  filter.filter(kept);
  std::vector<char> removed(points.size(), 0);
  for (const auto i : *filter.getRemovedIndices()) removed[static_cast<size_t>(i)] = 1;
  std::vector<uint32_t> indices;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!removed[i]) indices.push_back(static_cast<uint32_t>(i));
  }
  return indices;
}

}  // namespace covplan::testing_util
