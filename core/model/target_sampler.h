// Area-uniform random points on a mesh (paper §III-A: the target model "is converted to a
// point cloud"). Each triangle receives floor(area * density) points plus one more with
// probability equal to the fractional part, placed uniformly by the square-root barycentric
// method (Osada et al. 2002, "Shape distributions", eq. 1). Seeded: same mesh, density and
// seed give the same points on every machine with the same compiler.
#ifndef COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_
#define COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/model/target_set.h"
#include "core/model/triangle_mesh.h"
#include "core/model/voxel_filter.h"

namespace covplan {
namespace internal {
// 53 random bits to [0, 1): std::uniform_real_distribution is implementation-defined.
inline double Uniform53(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
}  // namespace internal

// The samples one at a time, f(position, triangle), in triangle order: nothing is held, so a
// caller that filters them as they come (VoxelFilterStream) needs memory for what it keeps only.
template <typename F>
void ForEachSurfaceSample(const TriangleMesh& mesh, double points_per_m2, uint64_t seed, F&& f) {
  std::mt19937_64 rng(seed);
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d a = mesh.corner(t, 0).cast<double>();
    const Eigen::Vector3d b = mesh.corner(t, 1).cast<double>();
    const Eigen::Vector3d c = mesh.corner(t, 2).cast<double>();
    const Eigen::Vector3d n2 = (b - a).cross(c - a);
    const double expected = 0.5 * n2.norm() * points_per_m2;
    auto count = static_cast<int64_t>(std::floor(expected));
    if (internal::Uniform53(rng) < expected - static_cast<double>(count)) ++count;
    for (int64_t i = 0; i < count; ++i) {
      const double r1 = std::sqrt(internal::Uniform53(rng));
      const double r2 = internal::Uniform53(rng);
      const Eigen::Vector3d p = (1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c;
      f(Eigen::Vector3f(p.cast<float>()), t);
    }
  }
}

// Samples as two parallel arrays (16 bytes a sample: millions of them exist only briefly).
struct SurfaceSamples {
  std::vector<Eigen::Vector3f> positions;
  std::vector<uint32_t> triangles;
};

SurfaceSamples SampleSurface(const TriangleMesh& mesh, double points_per_m2, uint64_t seed);

// The target points for the chosen samples (in the given order), each with its triangle's
// unit normal and element; storey is left 0 for the caller.
std::vector<TargetPoint> MakeTargets(const TriangleMesh& mesh, const SurfaceSamples& samples,
                                     const std::vector<uint32_t>& chosen);
// The same for the samples a VoxelFilterStream kept.
std::vector<TargetPoint> MakeTargets(const TriangleMesh& mesh,
                                     const std::vector<VoxelFilterStream::Kept>& kept);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_
