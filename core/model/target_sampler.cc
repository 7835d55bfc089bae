#include "core/model/target_sampler.h"

namespace covplan {
namespace {

TargetPoint TargetAt(const TriangleMesh& mesh, const Eigen::Vector3f& position, uint32_t t) {
  const Eigen::Vector3f normal = mesh.area_normal(t).cast<double>().normalized().cast<float>();
  return {position, normal, mesh.triangle_element[t], 0, t};
}

}  // namespace

SurfaceSamples SampleSurface(const TriangleMesh& mesh, double points_per_m2, uint64_t seed) {
  SurfaceSamples out;
  const auto expected_total = static_cast<size_t>(mesh.total_area() * points_per_m2 * 1.01) + 16;
  out.positions.reserve(expected_total);
  out.triangles.reserve(expected_total);
  ForEachSurfaceSample(mesh, points_per_m2, seed, [&](const Eigen::Vector3f& p, uint32_t t) {
    out.positions.push_back(p);
    out.triangles.push_back(t);
  });
  return out;
}

std::vector<TargetPoint> MakeTargets(const TriangleMesh& mesh, const SurfaceSamples& samples,
                                     const std::vector<uint32_t>& chosen) {
  std::vector<TargetPoint> targets;
  targets.reserve(chosen.size());
  for (uint32_t i : chosen)
    targets.push_back(TargetAt(mesh, samples.positions[i], samples.triangles[i]));
  return targets;
}

std::vector<TargetPoint> MakeTargets(const TriangleMesh& mesh,
                                     const std::vector<VoxelFilterStream::Kept>& kept) {
  std::vector<TargetPoint> targets;
  targets.reserve(kept.size());
  for (const VoxelFilterStream::Kept& k : kept)
    targets.push_back(TargetAt(mesh, k.position, k.triangle));
  return targets;
}

}  // namespace covplan
