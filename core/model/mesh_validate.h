// Validation and repair of an imported mesh (after the transform, so limits are in metres).
//
// Errors (InvalidArgument, with what to do): no triangles; a NaN/Inf coordinate; an extent
// above max_extent_m (a building > 2 km is almost surely in millimetres: use --scale 0.001);
// nothing left after removing degenerate triangles.
// Repairs (counted in the report): vertices closer than weld_tolerance_m are merged; triangles
// that are degenerate (repeated vertex or area below min_area_m2) are removed; unreferenced
// vertices are dropped. Non-watertight, double-sided and non-manifold meshes are accepted as
// they are: real BIM exports are all three.
#ifndef COVPLAN_CORE_MODEL_MESH_VALIDATE_H_
#define COVPLAN_CORE_MODEL_MESH_VALIDATE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

struct ValidateOptions {
  double weld_tolerance_m = 1e-5;
  double min_area_m2 = 1e-10;
  double max_extent_m = 2000.0;
  double min_extent_m = 0.5;  // below: warn (probably kilometres, or not a building)
};

struct ValidateReport {
  size_t input_triangles = 0;
  size_t merged_vertices = 0;
  size_t removed_degenerate = 0;
  std::vector<std::string> warnings;
};

absl::Status ValidateAndClean(const ValidateOptions& options, TriangleMesh& mesh,
                              ValidateReport* report);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_MESH_VALIDATE_H_
