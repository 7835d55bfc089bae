// TriangleMesh: the building as the model stage sees it after import. Z up, metres.
// Every triangle keeps the BIM element (assimp node or mesh name) it came from, so targets
// can be selected by element and results reported per element.
#ifndef COVPLAN_CORE_MODEL_TRIANGLE_MESH_H_
#define COVPLAN_CORE_MODEL_TRIANGLE_MESH_H_

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace covplan {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<uint32_t> triangle_element;  // index into element_names, one per triangle
  std::vector<std::string> element_names;

  size_t triangle_count() const { return triangles.size(); }
  Eigen::Vector3f corner(size_t t, int i) const { return vertices[triangles[t][i]]; }
  // Unnormalised normal from the winding (right-hand rule); length = 2 * area.
  Eigen::Vector3f area_normal(size_t t) const {
    return (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0));
  }
  double area(size_t t) const { return 0.5 * area_normal(t).cast<double>().norm(); }
  Eigen::Vector3f centroid(size_t t) const {
    return (corner(t, 0) + corner(t, 1) + corner(t, 2)) / 3.0f;
  }
  double total_area() const;
  // Axis-aligned bounds of the vertices; both zero for an empty mesh.
  void Bounds(Eigen::Vector3f& min, Eigen::Vector3f& max) const;
  // Append another mesh (vertices, triangles, elements by name).
  void Append(const TriangleMesh& other);
};

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TRIANGLE_MESH_H_
