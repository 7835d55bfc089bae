#include "core/model/target_sampler.h"

#include <cmath>
#include <random>

namespace covplan {
namespace {

// 53 random bits to [0, 1): std::uniform_real_distribution is implementation-defined.
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

SurfaceSamples SampleSurface(const TriangleMesh& mesh, double points_per_m2, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SurfaceSamples out;
  const auto expected_total = static_cast<size_t>(mesh.total_area() * points_per_m2 * 1.01) + 16;
  out.positions.reserve(expected_total);
  out.triangles.reserve(expected_total);
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d a = mesh.corner(t, 0).cast<double>();
    const Eigen::Vector3d b = mesh.corner(t, 1).cast<double>();
    const Eigen::Vector3d c = mesh.corner(t, 2).cast<double>();
    const Eigen::Vector3d n2 = (b - a).cross(c - a);
    const double expected = 0.5 * n2.norm() * points_per_m2;
    auto count = static_cast<int64_t>(std::floor(expected));
    if (Uniform(rng) < expected - static_cast<double>(count)) ++count;
    for (int64_t i = 0; i < count; ++i) {
      const double r1 = std::sqrt(Uniform(rng));
      const double r2 = Uniform(rng);
      const Eigen::Vector3d p = (1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c;
      out.positions.push_back(p.cast<float>());
      out.triangles.push_back(t);
    }
  }
  return out;
}

std::vector<TargetPoint> MakeTargets(const TriangleMesh& mesh, const SurfaceSamples& samples,
                                     const std::vector<uint32_t>& chosen) {
  std::vector<TargetPoint> targets;
  targets.reserve(chosen.size());
  for (uint32_t i : chosen) {
    const uint32_t t = samples.triangles[i];
    const Eigen::Vector3f normal = mesh.area_normal(t).cast<double>().normalized().cast<float>();
    targets.push_back({samples.positions[i], normal, mesh.triangle_element[t], 0, t});
  }
  return targets;
}

}  // namespace covplan
