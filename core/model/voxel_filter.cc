#include "core/model/voxel_filter.h"

#include <pcl/filters/uniform_sampling.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>

namespace covplan {

std::vector<TargetPoint> VoxelFilter(const std::vector<TargetPoint>& points, double leaf_m) {
  if (points.empty()) return {};
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZL>>();
  cloud->resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    auto& q = (*cloud)[i];
    q.x = points[i].position.x();
    q.y = points[i].position.y();
    q.z = points[i].position.z();
    q.label = static_cast<uint32_t>(i);  // carries the index through the filter
  }
  pcl::UniformSampling<pcl::PointXYZL> filter;
  filter.setInputCloud(cloud);
  filter.setRadiusSearch(leaf_m);  // UniformSampling's leaf size is this radius
  pcl::PointCloud<pcl::PointXYZL> kept;
  filter.filter(kept);
  std::vector<uint32_t> indices;
  indices.reserve(kept.size());
  for (const auto& q : kept) indices.push_back(q.label);
  std::sort(indices.begin(), indices.end());  // hash-map order is not an order to keep
  std::vector<TargetPoint> out;
  out.reserve(indices.size());
  for (uint32_t i : indices) out.push_back(points[i]);
  return out;
}

}  // namespace covplan
