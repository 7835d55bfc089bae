// PlanOptions (what a client sends: the `covplan plan` options as a message) to the core's
// PlanRequest, with the defaults and checks the CLI applies, so a service job and a local run
// of the same options give the same plan.
#ifndef COVPLAN_CORE_PLAN_PLAN_OPTIONS_H_
#define COVPLAN_CORE_PLAN_PLAN_OPTIONS_H_

#include <string_view>

#include "absl/status/statusor.h"
#include "core/plan/plan_builder.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

// A request covers at least this share of what the robot can see unless it says otherwise
// (PlanOptions.coverage_target; 0 is the paper's selection, stopping at min_reward alone).
inline constexpr double kDefaultCoverageTarget = 0.99;

// The sensor defaults to the bundle's robot's (then vlp16). With profile_names_only (a
// service), `sensor` must be a data-directory profile name, never a path.
absl::StatusOr<PlanRequest> ToPlanRequest(const v1::PlanOptions& options, const ModelBundle& bundle,
                                          bool profile_names_only = false);

// What a request will cost before it runs (for limits): the candidates it makes and the
// candidate-target pairs the reward stage tests: candidates × the targets within the sensor's
// max range of one, on average over up to 256 positions sampled on the reachable floor
// (targets binned in 2 m cells, a cell counted whole when its box reaches into range: an
// overestimate, 1.1–1.2× on the benchmark buildings). InvalidArgument when the start cannot be put
// on the navmesh (outside the model, or farther than the start tolerance from any floor).
// Deterministic.
// With the mip selector's refinement, candidates include the most it may add
// (MaxRefinedCandidates, candidate_refinement.h).
struct PlanEstimate {
  Eigen::Vector3f start;
  size_t candidates = 0;
  double targets_in_range = 0;  // per candidate, on average
  double candidate_target_pairs = 0;
};
absl::StatusOr<PlanEstimate> EstimatePlan(const PlanRequest& request, const ModelBundle& bundle);

// The work limit the server applies at CreatePlanJob and the CLI before it plans (both take a
// flag to change it; 0 = no limit).
inline constexpr double kDefaultMaxCandidateTargetPairs = 2e10;
// ResourceExhausted when the estimate is over max_pairs (> 0), naming the limit's flag and how
// to make the request smaller (`smaller`: e.g. "a larger --spacing or a smaller target").
absl::Status CheckPlanSize(const PlanEstimate& estimate, double max_pairs,
                           std::string_view limit_flag, std::string_view smaller);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_OPTIONS_H_
