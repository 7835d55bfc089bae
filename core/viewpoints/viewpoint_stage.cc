#include "core/viewpoints/viewpoint_stage.h"

#include <algorithm>

#include "absl/strings/str_format.h"
#include "core/model/profile_loader.h"
#include "core/util/stages.h"

namespace covplan {

SensorModel ToSensorModel(const v1::SensorProfile& s) {
  return {s.horizontal_fov_deg(), s.vertical_min_deg(), s.vertical_max_deg(), s.min_range_m(),
          s.max_range_m()};
}

Pose3 MountPose(const v1::RobotProfile& robot) {
  const auto& m = robot.sensor_mount();
  Pose3 p;
  p.position = Eigen::Vector3f(m.translation_m().x(), m.translation_m().y(), m.translation_m().z());
  p.rotation = RotationFromRpyDeg(m.roll_deg(), m.pitch_deg(), m.yaw_deg());
  return p;
}

absl::StatusOr<ViewpointResult> ComputeViewpoints(const ModelBundle& bundle,
                                                  const ViewpointRequest& request, Context& ctx) {
  auto r = ComputeRewardsOnly(bundle, request, ctx);
  if (!r.ok()) return r;
  if (auto s = SelectOnly(bundle, request, *r, ctx); !s.ok()) return s;
  return r;
}

absl::StatusOr<ViewpointResult> ComputeRewardsOnly(const ModelBundle& bundle,
                                                   const ViewpointRequest& request, Context& ctx) {
  if (auto s = ValidateSensorProfile(request.sensor); !s.ok()) return s;
  const v1::RobotProfile& robot = bundle.manifest.params().robot();
  const SensorModel sensor = ToSensorModel(request.sensor);
  const Pose3 mount = MountPose(robot);
  ViewpointResult r;

  {
    ScopedStage stage(ctx, stages::kCandidates);
    if (request.start) {
      r.start_requested = *request.start;
    } else {
      auto start = DefaultStart(bundle);
      if (!start.ok()) return start.status();
      r.start_requested = *start;
      r.start_defaulted = true;
    }
    CandidateOptions co = request.candidates;
    co.seed = request.seed;
    auto set = GenerateCandidates(bundle, r.start_requested, co, sensor, mount);
    if (!set.ok()) return set.status();
    r.candidates = std::move(*set);
  }
  if (auto s = ctx.CheckCancelled(stages::kCandidates); !s.ok()) return s;

  {
    ScopedStage stage(ctx, stages::kReward);
    for (Check c : request.visibility.checks) {
      if (c == Check::kSelfMask && !r.self_mask) {
        r.self_mask = std::make_shared<const SelfOcclusionMask>(robot, mount, request.mask_points);
        r.self_mask_blocked_fraction = r.self_mask->blocked_fraction();
        if (r.self_mask_blocked_fraction > 0.99) {
          return absl::InvalidArgumentError(absl::StrFormat(
              "robot '%s': the sensor mount lies inside a body part (%.0f %% of directions "
              "blocked); fix the profile's sensor_mount or body",
              robot.name(), 100 * r.self_mask_blocked_fraction));
        }
      }
    }
    auto rewards = ComputeRewards(bundle, r.candidates.candidates, sensor, r.self_mask.get(),
                                  request.visibility, ctx);
    if (!rewards.ok()) return rewards.status();
    r.rewards = std::move(*rewards);
  }
  if (auto s = ctx.CheckCancelled(stages::kReward); !s.ok()) return s;
  {
    ScopedStage stage(ctx, stages::kReachability);
    r.reachable = bundle.navmesh->ReachableFrom(r.candidates.start.polygon);
    const int yaws =
        r.candidates.position_count == 0
            ? 1
            : static_cast<int>(r.candidates.candidates.size() / r.candidates.position_count);
    UnreachablePartOptions uo;
    uo.spacing_m = std::max(uo.spacing_m, request.candidates.spacing_m);
    auto parts = FindUnreachableParts(bundle, r.reachable, sensor, mount, std::max(yaws, 1),
                                      r.self_mask.get(), request.visibility, uo, request.seed, ctx);
    if (!parts.ok()) return parts.status();
    r.unreachable = std::move(*parts);
  }
  if (auto s = ctx.CheckCancelled(stages::kReachability); !s.ok()) return s;
  return r;
}

absl::Status SelectOnly(const ModelBundle& bundle, const ViewpointRequest& request,
                        ViewpointResult& r, Context& ctx) {
  ScopedStage stage(ctx, stages::kSelection);
  SelectionOptions so = request.selection;
  so.seed = request.seed;
  bool refinement_time_limited = false;
  if (so.selector == Selector::kMip && request.refinement.rounds > 0) {
    auto refined = RefineCandidates(bundle, request, request.refinement, r, ctx);
    if (!refined.ok()) return refined.status();
    r.refined_candidates += refined->total_added();
    r.refinement_rounds_run += static_cast<int>(refined->added.size());
    refinement_time_limited = refined->time_limited;
  }
  auto selection = SelectViewpoints(r.rewards.visible, bundle.targets.size(), so, ctx);
  if (!selection.ok()) return selection.status();
  r.selection = std::move(*selection);
  if (refinement_time_limited && r.selection.solver_note.empty()) {
    r.selection.solver_note =
        "a search of the candidate refinement stopped at its time limit; a faster or less busy "
        "machine may find another plan";
    ctx.Warn("selection: " + r.selection.solver_note);
  }
  return absl::OkStatus();
}

}  // namespace covplan
