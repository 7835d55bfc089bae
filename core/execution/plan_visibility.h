// What each viewpoint of a plan sees while the plan is executed: the reward stage's visibility
// chain (ComputeRewards, with the plan's sensor, checks and the robot's self-occlusion) run on
// the plan's sensor poses, for the coverage recorded so far, the coverage a skipped stop loses,
// and where a stop whose base pose is blocked may move (route_monitor.h, StopRelocation).
//
// Thread safety: a PlanVisibility is immutable once computed; Relocation() may be called from
// any thread (each call runs its own visibility queries on the bundle, which is read-only).
#ifndef COVPLAN_CORE_EXECUTION_PLAN_VISIBILITY_H_
#define COVPLAN_CORE_EXECUTION_PLAN_VISIBILITY_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/execution/route_monitor.h"
#include "core/model/model_bundle.h"
#include "core/util/context.h"
#include "core/viewpoints/self_occlusion_mask.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

class PlanVisibility {
 public:
  // The bundle must outlive the result (it is kept by pointer for Relocation).
  static absl::StatusOr<std::shared_ptr<const PlanVisibility>> Compute(const ModelBundle& bundle,
                                                                       const v1::Plan& plan,
                                                                       Context& ctx);

  const std::vector<uint32_t>& visible(int waypoint) const { return visible_[waypoint]; }
  // How many of the plan's viewpoints see target t.
  uint32_t cover_count(uint32_t t) const { return cover_count_[t]; }
  size_t covered() const { return covered_; }  // targets some viewpoint sees
  size_t target_count() const { return cover_count_.size(); }

  // Targets the sensor of viewpoint k sees when its base stands at `base` instead (the sensor
  // keeps its offset from the base and its orientation).
  // With `only`, just those targets are tested.
  std::vector<std::vector<uint32_t>> VisibleFrom(
      int k, const std::vector<Eigen::Vector3f>& bases,
      std::shared_ptr<const std::vector<uint32_t>> only = {}) const;
  // The rule for a blocked stop: among the candidates (nearest first, on rings), the nearest
  // ring holding one that still sees min_kept_share of the targets no other viewpoint of the
  // plan sees (moving a sensor by a few centimetres already changes a few grazing rays), and
  // on it the candidate seeing the most of them.
  StopRelocation Relocation(double min_kept_share = 0.98) const;

 private:
  const ModelBundle* bundle_ = nullptr;
  v1::Plan plan_;
  std::unique_ptr<const SelfOcclusionMask> mask_;
  std::vector<std::vector<uint32_t>> visible_;
  std::vector<uint32_t> cover_count_;
  size_t covered_ = 0;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_PLAN_VISIBILITY_H_
