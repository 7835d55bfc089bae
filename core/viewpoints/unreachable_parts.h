// Walkable parts of the building the robot cannot reach from its start, and what could be seen
// from them: the coverage report's "in unreachable parts" (plan-json.md), so a target that is
// unseen because a storey or a room is cut off is told apart from one no floor can see
// (an exterior face, a slab's underside).
//
// A part is a connected set of navmesh polygons not reachable from the start, of at least
// min_area_m2 and mostly under a roof (UnderRoofShare >= min_under_roof), so the top of a flat
// roof, of a suspended ceiling without a slab above, or of a table is not one (a model with no
// roof at all, under 10 m² of floor under anything, needs no roof over a part). The largest
// max_parts parts get candidates (spacing_m apart, at most max_candidates each, the request's
// yaws) and the request's visibility chain.
// Thread safety: as ComputeRewards; cancellation is checked between parts.
#ifndef COVPLAN_CORE_VIEWPOINTS_UNREACHABLE_PARTS_H_
#define COVPLAN_CORE_VIEWPOINTS_UNREACHABLE_PARTS_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/viewpoints/candidate_generator.h"
#include "core/viewpoints/self_occlusion_mask.h"
#include "core/viewpoints/visibility.h"

namespace covplan {

struct UnreachablePartOptions {
  double min_area_m2 = 4.0;
  double min_under_roof = 0.5;
  size_t max_parts = 32;
  double spacing_m = 1.0;
  size_t max_candidates = 400;
};

struct UnreachablePart {
  std::vector<uint64_t> polygons;  // sorted
  double area_m2 = 0;
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // the polygon centre nearest its middle
  int storey = 0;
  std::vector<uint32_t> visible;  // sorted targets some candidate on it sees
};

// Largest first. `reachable` = the polygons reachable from the start, sorted.
absl::StatusOr<std::vector<UnreachablePart>> FindUnreachableParts(
    const ModelBundle& bundle, const std::vector<uint64_t>& reachable, const SensorModel& sensor,
    const Pose3& mount, int yaws, const SelfOcclusionMask* mask,
    const VisibilityOptions& visibility, const UnreachablePartOptions& options, uint64_t seed,
    Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_UNREACHABLE_PARTS_H_
