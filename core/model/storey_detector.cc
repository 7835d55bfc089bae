#include "core/model/storey_detector.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace covplan {

std::vector<StoreyLevel> DetectStoreys(const TriangleMesh& mesh, const StoreyOptions& options) {
  struct Bin {
    double area = 0.0;
    double weighted_z = 0.0;
  };
  std::map<int64_t, Bin> bins;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d n = mesh.area_normal(t).cast<double>();
    const double len = n.norm();
    if (len <= 0.0 || n.z() / len < 0.9) continue;
    const double area = 0.5 * len;
    const double z = mesh.centroid(t).z();
    Bin& b = bins[static_cast<int64_t>(std::floor(z / options.bin_m))];
    b.area += area;
    b.weighted_z += area * z;
  }
  std::vector<std::pair<double, int64_t>> by_area;
  for (const auto& [key, bin] : bins) by_area.emplace_back(bin.area, key);
  std::sort(by_area.begin(), by_area.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<StoreyLevel> levels;
  const double min_area =
      by_area.empty() ? 0.0
                      : std::max(options.min_area_m2, options.min_fraction * by_area[0].first);
  for (const auto& [area, key] : by_area) {
    if (area < min_area && !levels.empty()) break;
    double sum_area = 0.0, sum_z = 0.0;
    for (int64_t k = key - 1; k <= key + 1; ++k) {
      auto it = bins.find(k);
      if (it == bins.end()) continue;
      sum_area += it->second.area;
      sum_z += it->second.weighted_z;
    }
    const double z = sum_z / sum_area;
    const bool separate = std::all_of(levels.begin(), levels.end(), [&](const StoreyLevel& l) {
      return std::abs(l.height_m - z) >= options.min_separation_m;
    });
    if (separate) levels.push_back({z, sum_area, 0.0, {}, {}});
    if (area < min_area) break;  // the fallback level for a tiny model
  }
  if (levels.empty()) {
    Eigen::Vector3f lo, hi;
    mesh.Bounds(lo, hi);
    levels.push_back({lo.z(), 0.0, 0.0, {}, {}});
  }
  std::sort(levels.begin(), levels.end(),
            [](const StoreyLevel& a, const StoreyLevel& b) { return a.height_m < b.height_m; });
  for (size_t i = 0; i < levels.size(); ++i) levels[i].name = "storey " + std::to_string(i);
  return levels;
}

int StoreyOf(const std::vector<StoreyLevel>& levels, double z, double tolerance_m) {
  int index = 0;
  for (size_t i = 0; i < levels.size(); ++i) {
    if (levels[i].height_m <= z + tolerance_m) index = static_cast<int>(i);
  }
  return index;
}

}  // namespace covplan
