// Visibility of targets from candidates and the reward (paper §III-C): a chain of checks,
// cheapest first, the first failure stops.
//
//   range_fov      range and field of view with true azimuth/elevation (sensor_model.h)
//   self_mask      the robot's own body (self_occlusion_mask.h)
//   backface_normal  dot(target normal, sensor − target) > 0; two-sided targets pass
//   backface_sdf   dot(SDF gradient at the target, sensor − target) > 0 (the paper's SDF test
//                  as a proper back-face test)
//   backface_sdf_components  the original code's SDF test, for comparison: visible only if
//                  every component of the gradient and of (sensor − target) agree in sign (a
//                  zero agrees with anything); it rejects any target whose gradient has a tiny
//                  opposite component, so it is much stricter than a back-face test
//   occlusion_embree   no triangle between sensor and target (exact; end epsilon)
//   occlusion_octomap  OctoMap castRay hits a voxel within √3/2·res + tolerance of the target
//
// Only targets within max range are tested (TargetIndex), and by default not those of cells
// the occlusion cull finds hidden (VisibilityOptions::cull_samples). The loop runs in parallel over
// candidates (oneTBB); each candidate's visible set is sorted target ids, so the result is the
// same for any thread count.
#ifndef COVPLAN_CORE_VIEWPOINTS_VISIBILITY_H_
#define COVPLAN_CORE_VIEWPOINTS_VISIBILITY_H_

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/viewpoints/candidate_generator.h"
#include "core/viewpoints/self_occlusion_mask.h"
#include "core/viewpoints/visibility_sets.h"

namespace covplan {

enum class Check {
  kRangeFov,
  kSelfMask,
  kBackfaceNormal,
  kBackfaceSdf,
  kOcclusionEmbree,
  kOcclusionOctomap,
  kBackfaceSdfComponents,
};
inline constexpr int kCheckCount = 7;

const char* CheckName(Check check);
absl::StatusOr<Check> ParseCheck(const std::string& name);
std::vector<Check> DefaultChecks();

struct VisibilityOptions {
  std::vector<Check> checks = DefaultChecks();
  float embree_end_epsilon_m = 0.02f;  // the target's own surface
  double octomap_tolerance_m = 0.005;  // paper's config (the original read it as int: 0)
  // Only these targets are tested (sorted ids; null: all): for questions about a few targets,
  // such as whether a moved stop still sees its own (core/execution/plan_visibility.h).
  std::shared_ptr<const std::vector<uint32_t>> only_targets;
  // Occlusion cull, when the chain ends with occlusion_embree (and only_targets is null): a
  // candidate takes the targets cell by cell (1 m cells of the target index); for a cell of
  // more than 2 × cull_samples targets, max(cull_samples, 6) of them (the extremes along each
  // axis, then ids spread over the cell) are traced first, and when each of those is blocked at
  // least cull_margin_m before it (behind a slab or a wall, not by the cell's own surfaces), the
  // cell's targets are left out untested (CheckStats::culled), before any other check. Not
  // exact: a cell of which only an untraced part shows through an opening is lost
  // (docs/benchmarks.md measures the difference). 0: off, every target is tested; off too where
  // the index had to coarsen its cells. Before its sample rays, a cell of another storey behind
  // a closed floor slab (slab_cull.h) is left out without a ray.
  int cull_samples = 16;
  float cull_margin_m = 1.2f;
};

struct CheckStats {
  std::array<uint64_t, kCheckCount> tested{};
  std::array<uint64_t, kCheckCount> passed{};
  uint64_t culled = 0;       // targets of culled cells, left out untested (in no check's count)
  uint64_t cull_rays = 0;    // the cull's sample rays
  uint64_t slab_culled = 0;  // of culled, those behind a closed slab (no ray cast for them)

  CheckStats& operator+=(const CheckStats& o) {
    for (int k = 0; k < kCheckCount; ++k) {
      tested[k] += o.tested[k];
      passed[k] += o.passed[k];
    }
    culled += o.culled;
    cull_rays += o.cull_rays;
    slab_culled += o.slab_culled;
    return *this;
  }
};

struct RewardResult {
  VisibilitySets visible;  // per candidate, the target ids it sees
  CheckStats stats;
  std::vector<Check> chain;  // the checks in the order they ran
};

// `mask` may be null when the chain has no self_mask check.
absl::StatusOr<RewardResult> ComputeRewards(const ModelBundle& bundle,
                                            const std::vector<Candidate>& candidates,
                                            const SensorModel& sensor,
                                            const SelfOcclusionMask* mask,
                                            const VisibilityOptions& options, Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_VISIBILITY_H_
