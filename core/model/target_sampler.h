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

std::vector<TargetPoint> SampleSurface(const TriangleMesh& mesh, double points_per_m2,
                                       uint64_t seed);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TARGET_SAMPLER_H_
