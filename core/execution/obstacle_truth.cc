#include "core/execution/obstacle_truth.h"

#include <algorithm>

#include "core/model/navmesh_builder.h"
#include "core/util/vec3_proto.h"

namespace covplan {
namespace {

void AppendBox(TriangleMesh& m, const BoxObstacle& b) {
  const uint32_t base = static_cast<uint32_t>(m.vertices.size());
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? b.hi.x() : b.lo.x(), i & 2 ? b.hi.y() : b.lo.y(),
                            i & 4 ? b.hi.z() : b.lo.z());
  }
  // Outward winding: bottom, top, then the four sides.
  const uint32_t faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  const uint32_t element = static_cast<uint32_t>(m.element_names.size());
  m.element_names.push_back("obstacle box");
  for (const auto& f : faces) {
    m.triangles.push_back({base + f[0], base + f[1], base + f[2]});
    m.triangle_element.push_back(element);
  }
}

}  // namespace

bool BoxObstacle::Contains(const Eigen::Vector3f& p) const {
  return p.x() > lo.x() && p.x() < hi.x() && p.y() > lo.y() && p.y() < hi.y() &&
         p.z() > lo.z() - 0.5f && p.z() < hi.z();
}

absl::StatusOr<std::unique_ptr<NavMesh>> NavMeshWithBoxes(const ModelBundle& bundle,
                                                          const std::vector<BoxObstacle>& boxes,
                                                          Context& ctx) {
  const auto& params = bundle.manifest.params();
  NavMeshOptions no;
  no.agent = bundle.navmesh->agent();
  no.agent.radius_m += params.navmesh_cell_m();
  no.cell_m = params.navmesh_cell_m();
  no.cell_height_m = params.navmesh_cell_height_m();
  no.double_sided_floors = params.double_sided_floors();
  TriangleMesh mesh = bundle.mesh;
  mesh.Append(bundle.nav_floors);
  for (const auto& b : boxes) AppendBox(mesh, b);
  return BuildNavMesh(mesh, no, ctx);
}

absl::StatusOr<std::vector<char>> ReachableWithBoxes(const ModelBundle& bundle,
                                                     const v1::Plan& plan,
                                                     const std::vector<BoxObstacle>& boxes,
                                                     float reach_tolerance_m, Context& ctx) {
  auto nav = NavMeshWithBoxes(bundle, boxes, ctx);
  if (!nav.ok()) return nav.status();
  std::vector<char> reachable(plan.viewpoints_size(), 0);
  if (plan.route_size() == 0) return reachable;
  auto from = (*nav)->Snap(ToVector3f(plan.route(0)), 0.5);
  if (!from.ok()) return reachable;
  const auto part = (*nav)->ReachableFrom(from->polygon);
  for (int k = 0; k < plan.viewpoints_size(); ++k) {
    const Eigen::Vector3f b = ToVector3f(plan.viewpoints(k).base_position());
    auto on = (*nav)->Snap(b, reach_tolerance_m);
    reachable[k] = on.ok() && (on->position - b).head<2>().norm() <= reach_tolerance_m &&
                   std::binary_search(part.begin(), part.end(), on->polygon);
  }
  return reachable;
}

std::vector<Eigen::Vector3f> BoxSides(const BoxObstacle& b, float spacing_m) {
  std::vector<Eigen::Vector3f> out;
  for (float z = b.lo.z() + 0.25f; z <= b.hi.z() + 1e-3f; z += spacing_m) {
    for (float x = b.lo.x(); x <= b.hi.x() + 1e-3f; x += spacing_m) {
      out.emplace_back(x, b.lo.y(), z);
      out.emplace_back(x, b.hi.y(), z);
    }
    for (float y = b.lo.y(); y <= b.hi.y() + 1e-3f; y += spacing_m) {
      out.emplace_back(b.lo.x(), y, z);
      out.emplace_back(b.hi.x(), y, z);
    }
  }
  return out;
}

}  // namespace covplan
