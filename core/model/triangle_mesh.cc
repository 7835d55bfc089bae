#include "core/model/triangle_mesh.h"

#include <unordered_map>

namespace covplan {

double TriangleMesh::total_area() const {
  double sum = 0.0;
  for (size_t t = 0; t < triangles.size(); ++t) sum += area(t);
  return sum;
}

void TriangleMesh::Bounds(Eigen::Vector3f& min, Eigen::Vector3f& max) const {
  if (vertices.empty()) {
    min.setZero();
    max.setZero();
    return;
  }
  min = max = vertices.front();
  for (const auto& v : vertices) {
    min = min.cwiseMin(v);
    max = max.cwiseMax(v);
  }
}

void TriangleMesh::Append(const TriangleMesh& other) {
  const auto base = static_cast<uint32_t>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  std::unordered_map<std::string, uint32_t> by_name;
  for (uint32_t i = 0; i < element_names.size(); ++i) by_name.emplace(element_names[i], i);
  std::vector<uint32_t> remap(other.element_names.size());
  for (size_t i = 0; i < other.element_names.size(); ++i) {
    auto [it, inserted] =
        by_name.emplace(other.element_names[i], static_cast<uint32_t>(element_names.size()));
    if (inserted) element_names.push_back(other.element_names[i]);
    remap[i] = it->second;
  }
  for (size_t t = 0; t < other.triangles.size(); ++t) {
    const auto& tri = other.triangles[t];
    triangles.push_back({tri[0] + base, tri[1] + base, tri[2] + base});
    triangle_element.push_back(remap[other.triangle_element[t]]);
  }
}

}  // namespace covplan
