// The options of the viewpoint and route stages (start, sensor, candidates, visibility chain,
// selection, TSP), shared by `covplan viewpoints` and `covplan plan`, local or remote. They
// become a v1::PlanOptions message, which core's ToPlanRequest turns into the request, so a
// local run and a service job of the same options give the same plan.
#ifndef COVPLAN_CLIENT_CLI_VIEWPOINT_FLAGS_H_
#define COVPLAN_CLIENT_CLI_VIEWPOINT_FLAGS_H_

#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "client/flags/flags.h"
#include "core/plan/plan_options.h"
#include "covplan/v1/plan.pb.h"

namespace covplan::cli {

struct ViewpointFlags {
  std::string start, sensor, selector, checks, tsp = "ils";  // selector "": PlanOptions' default
  uint32_t min_reward = 100, max_lost = 99;
  std::optional<flags::Opt> min_reward_flag;  // set only when --min-reward was given
  double coverage_target = kDefaultCoverageTarget;
  double mip_time_limit_s = 30;
  uint32_t refinement_rounds = 5;
  std::string objective = "stops";
  double scan_time_s = -1, speed_mps = 0;  // unset: the profiles' values
  double overlap = 0, spacing = 0.6;
  uint64_t seed = 0;
  bool return_to_start = false;
  bool exact_occlusion = false;  // --exact-occlusion: no occlusion cull
  double max_candidate_target_pairs = kDefaultMaxCandidateTargetPairs;  // 0: no limit
  std::string map_frame, map_alignment;  // --map-frame NAME, --map-alignment x,y,z,yaw_deg
};

// The work limit of a local plan (the server's default and message; EstimatePlan): OK, or the
// error to print.
absl::Status CheckLocalPlanSize(const ViewpointFlags& flags, const PlanRequest& request,
                                const ModelBundle& bundle);

// with_route: also the TSP options (covplan plan).
std::shared_ptr<ViewpointFlags> AddViewpointFlags(flags::Command app, bool with_route);
absl::StatusOr<v1::PlanOptions> ToPlanOptions(const ViewpointFlags& flags);

}  // namespace covplan::cli

#endif  // COVPLAN_CLIENT_CLI_VIEWPOINT_FLAGS_H_
