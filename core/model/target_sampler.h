// Area-uniform random points on a mesh (paper §III-A: the target model "is converted to a
// point cloud"). Each triangle receives floor(area * density) points plus one more with
// probability equal to the fractional part, placed uniformly by the square-root barycentric
// method (Osada et al. 2002, "Shape distributions", eq. 1). Seeded: same mesh, density and
// seed give the same points on every machine with the same compiler.
#ifndef COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_
#define COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_

#include <cstdint>
#include <vector>

#include "core/model/target_set.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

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

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_
