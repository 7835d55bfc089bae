#include "core/model/mesh_validate.h"

#include <cmath>
#include <unordered_map>

#include "absl/strings/str_format.h"

namespace covplan {
namespace {

struct CellHash {
  size_t operator()(const std::array<int64_t, 3>& k) const {
    // Unsigned: the products wrap instead of overflowing (signed overflow is undefined).
    return static_cast<size_t>(static_cast<uint64_t>(k[0]) * 73856093ULL ^
                               static_cast<uint64_t>(k[1]) * 19349663ULL ^
                               static_cast<uint64_t>(k[2]) * 83492791ULL);
  }
};

}  // namespace

absl::Status ValidateAndClean(const ValidateOptions& options, TriangleMesh& mesh,
                              ValidateReport* report) {
  ValidateReport local;
  ValidateReport& r = report != nullptr ? *report : local;
  r.input_triangles = mesh.triangles.size();
  if (mesh.triangles.empty() || mesh.vertices.empty()) {
    return absl::InvalidArgumentError("the model has no triangles; export surfaces, not points");
  }
  // Beyond 1e9 m no export is a building (georeferenced models are within ~1e7 m), and the
  // weld grid below must stay within int64.
  constexpr float kMaxCoordinate = 1e9f;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "vertex %d has a non-finite coordinate (NaN or Inf); repair the export", i));
    }
    if (mesh.vertices[i].cwiseAbs().maxCoeff() > kMaxCoordinate) {
      return absl::InvalidArgumentError(
          absl::StrFormat("vertex %d lies %.3g m from the origin: not a building model in metres",
                          i, mesh.vertices[i].cwiseAbs().maxCoeff()));
    }
  }
  for (const auto& t : mesh.triangles) {
    for (uint32_t i : t) {
      if (i >= mesh.vertices.size()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("a triangle references vertex %d of %d", i, mesh.vertices.size()));
      }
    }
  }

  // Weld: vertices falling into the same tolerance cell become one (first one wins).
  const double inv = 1.0 / options.weld_tolerance_m;
  std::unordered_map<std::array<int64_t, 3>, uint32_t, CellHash> cells;
  cells.reserve(mesh.vertices.size());
  std::vector<uint32_t> remap(mesh.vertices.size());
  std::vector<Eigen::Vector3f> welded;
  welded.reserve(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i].cast<double>() * inv;
    const std::array<int64_t, 3> key{std::llround(p.x()), std::llround(p.y()), std::llround(p.z())};
    auto [it, inserted] = cells.emplace(key, static_cast<uint32_t>(welded.size()));
    if (inserted) welded.push_back(mesh.vertices[i]);
    remap[i] = it->second;
  }

  // Drop degenerate triangles, then unreferenced vertices.
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<uint32_t> elements;
  triangles.reserve(mesh.triangles.size());
  elements.reserve(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const std::array<uint32_t, 3> tri{remap[mesh.triangles[t][0]], remap[mesh.triangles[t][1]],
                                      remap[mesh.triangles[t][2]]};
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
    const Eigen::Vector3d a = welded[tri[0]].cast<double>();
    const double area2 =
        (welded[tri[1]].cast<double>() - a).cross(welded[tri[2]].cast<double>() - a).norm();
    if (0.5 * area2 < options.min_area_m2) continue;
    triangles.push_back(tri);
    elements.push_back(mesh.triangle_element[t]);
  }
  r.removed_degenerate = mesh.triangles.size() - triangles.size();
  if (triangles.empty()) {
    return absl::InvalidArgumentError(
        "every triangle of the model is degenerate (zero area); check the export's units");
  }
  std::vector<uint32_t> compact(welded.size(), UINT32_MAX);
  std::vector<Eigen::Vector3f> vertices;
  for (auto& tri : triangles) {
    for (auto& i : tri) {
      if (compact[i] == UINT32_MAX) {
        compact[i] = static_cast<uint32_t>(vertices.size());
        vertices.push_back(welded[i]);
      }
      i = compact[i];
    }
  }
  r.merged_vertices = mesh.vertices.size() - welded.size();
  mesh.vertices = std::move(vertices);
  mesh.triangles = std::move(triangles);
  mesh.triangle_element = std::move(elements);

  Eigen::Vector3f lo, hi;
  mesh.Bounds(lo, hi);
  const double extent = (hi - lo).maxCoeff();
  if (extent > options.max_extent_m) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the model spans %.0f m (more than %.0f m): it is probably in millimetres (use --scale "
        "0.001) or centimetres (--scale 0.01)",
        extent, options.max_extent_m));
  }
  if (extent < options.min_extent_m) {
    r.warnings.push_back(absl::StrFormat(
        "the model spans only %.3f m: if it is in kilometres use --scale 1000", extent));
  }
  return absl::OkStatus();
}

}  // namespace covplan
