#include "core/plan/plan_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/plan/coverage_report.h"
#include "core/plan/mission_time.h"
#include "core/plan/plan_export.h"
#include "core/route/path_costs.h"
#include "core/util/stages.h"

namespace covplan {
namespace {

// The mission-time objective: the selection's stops moved to nearby candidates or dropped while
// the coverage target (or, without one, the selection's own coverage) holds.
absl::Status ImproveForMissionTime(const ModelBundle& bundle, const PlanRequest& request,
                                   ViewpointResult& v, Context& ctx) {
  const auto& visible = v.rewards.visible;
  const size_t targets = bundle.targets.size();
  // Observable = covered + seen but left uncovered (set_cover.h, Selection).
  const auto n_observable = static_cast<double>(v.selection.covered + v.selection.below_min_reward);
  const double target = request.viewpoints.selection.coverage_target;
  size_t required = target > 0 ? static_cast<size_t>(std::ceil(target * n_observable - 1e-9))
                               : v.selection.covered;
  required = std::min(required, v.selection.covered);  // never more than the selection has
  MissionOptions mo;
  mo.speed_mps = request.speed_mps;
  mo.scan_time_s = request.scan_time_s;
  mo.tsp = request.tsp;
  mo.tsp.seed = request.viewpoints.seed;
  mo.tsp.cancel = ctx.cancel_token();
  ScopedStage stage(ctx, stages::kMission);
  auto m = ImproveMissionTime(bundle, v.candidates, visible, targets, v.selection.chosen, required,
                              mo, ctx);
  if (!m.ok()) return m.status();
  if (auto s = ctx.CheckCancelled(stages::kMission); !s.ok()) return s;
  Selection s = SelectionOf(visible, targets, m->chosen);
  s.lower_bound = v.selection.lower_bound;
  s.proven_optimal = v.selection.proven_optimal && s.chosen.size() == v.selection.chosen.size();
  s.solver_note = v.selection.solver_note;
  s.cover_groups = v.selection.cover_groups;
  v.selection = std::move(s);
  ctx.Log(LogLevel::kInfo,
          absl::StrFormat("mission time: %d stops moved, %d dropped: %.0f s -> %.0f s on the "
                          "search's tours",
                          m->moved, m->dropped, m->mission_time_before_s, m->mission_time_after_s));
  return absl::OkStatus();
}

// The stops of a selection (the start, then each viewpoint's base waypoint: the sensor pose
// composed with the inverse mount, snapped to the navmesh; candidates were sampled on it, so the
// snap only re-finds their polygon), their navmesh path costs, the visiting order and the route
// (none when some stop cannot be reached: tour.cost is then infinite).
struct OrderedStops {
  std::vector<NavPoint> stops;
  TspResult tour;
  Route route;
  std::vector<std::pair<uint32_t, uint32_t>>
      unreachable;  // stop pairs the navmesh does not connect
};

absl::StatusOr<OrderedStops> OrderStops(const ModelBundle& bundle, const PlanRequest& request,
                                        const ViewpointResult& v, Context& ctx) {
  OrderedStops out;
  const Pose3 mount_inverse = MountPose(bundle.manifest.params().robot()).Inverse();
  out.stops.push_back(v.candidates.start);
  for (uint32_t c : v.selection.chosen) {
    const Pose3 base = v.candidates.candidates[c].sensor * mount_inverse;
    auto snapped = bundle.navmesh->Snap(base.position, 0.3);
    if (!snapped.ok()) return snapped.status();
    out.stops.push_back(*snapped);
  }
  PathCosts costs;
  {
    ScopedStage stage(ctx, stages::kTspCosts);
    costs = ComputePathCosts(*bundle.navmesh, out.stops, ctx);
    if (auto s = ctx.CheckCancelled(stages::kTspCosts); !s.ok()) return s;
  }
  for (const auto& [i, j] : costs.unreachable) {
    out.unreachable.push_back({i, j});
  }
  {
    ScopedStage stage(ctx, stages::kTspOrder);
    TspOptions o = request.tsp;
    o.seed = request.viewpoints.seed;
    o.cancel = ctx.cancel_token();
    if (o.solver == TspSolver::kExact && out.stops.size() > 13) o.solver = TspSolver::kIls;
    auto t = SolveTsp(costs.costs, o);
    if (!t.ok()) return t.status();
    out.tour = std::move(*t);
  }
  if (!std::isfinite(out.tour.cost)) return out;  // no route: the caller says why
  ScopedStage stage(ctx, stages::kRoute);
  std::vector<NavPoint> waypoints;
  for (uint32_t k : out.tour.order) waypoints.push_back(out.stops[k]);
  if (request.tsp.return_to_start) waypoints.push_back(out.stops[0]);
  auto route = BuildRoute(*bundle.navmesh, waypoints);
  if (auto s = ctx.CheckCancelled(stages::kRoute); !s.ok()) return s;
  if (!route.ok()) return route.status();
  out.route = std::move(*route);
  return out;
}

}  // namespace

absl::StatusOr<PlanResult> BuildPlan(const ModelBundle& bundle, const PlanRequest& request,
                                     Context& ctx) {
  auto rewards = ComputeRewardsOnly(bundle, request.viewpoints, ctx);
  if (!rewards.ok()) return rewards.status();
  return BuildPlanFromRewards(bundle, request, std::move(*rewards), ctx);
}

absl::StatusOr<PlanResult> BuildPlanFromRewards(const ModelBundle& bundle,
                                                const PlanRequest& request, ViewpointResult rewards,
                                                Context& ctx) {
  PlanResult out;
  out.viewpoints = std::move(rewards);
  if (auto s = SelectOnly(bundle, request.viewpoints, out.viewpoints, ctx); !s.ok()) return s;
  std::optional<Selection> original;  // the selector's answer, when the mission search ran
  if (request.objective == Objective::kMissionTime) {
    original = out.viewpoints.selection;
    if (auto s = ImproveForMissionTime(bundle, request, out.viewpoints, ctx); !s.ok()) return s;
  }
  auto ordered = OrderStops(bundle, request, out.viewpoints, ctx);
  if (!ordered.ok()) return ordered.status();
  auto sorted = [](std::vector<uint32_t> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  if (original.has_value() && sorted(original->chosen) != sorted(out.viewpoints.selection.chosen)) {
    // The search judged its moves on its own tours; the plan's tour of the selection it started
    // from may still be the faster mission. Keep whichever plan tour is.
    std::swap(*original, out.viewpoints.selection);
    auto before = OrderStops(bundle, request, out.viewpoints, ctx);
    if (auto st = ctx.CheckCancelled(stages::kRoute); !st.ok()) return st;
    auto mission_s = [&](const OrderedStops& o) {
      if (!std::isfinite(o.tour.cost)) return std::numeric_limits<double>::infinity();
      return MissionTime(o.route.length_m, o.stops.size() - 1, request.speed_mps,
                         request.scan_time_s);
    };
    if (before.ok() && mission_s(*before) <= mission_s(*ordered)) {
      ctx.Log(LogLevel::kInfo,
              absl::StrFormat("mission time: the selection's own tour is no slower (%.0f s "
                              "against %.0f s): its stops are kept",
                              mission_s(*before), mission_s(*ordered)));
      ordered = std::move(before);
    } else {
      std::swap(*original, out.viewpoints.selection);
    }
  }
  for (const auto& [i, j] : ordered->unreachable) {
    ctx.Warn(absl::StrFormat("stops %d and %d are not connected on the navmesh", i, j));
  }
  const ViewpointResult& v = out.viewpoints;
  const auto& chosen = v.selection.chosen;
  const TspResult& tour = ordered->tour;
  if (!std::isfinite(tour.cost)) {
    return absl::FailedPreconditionError(
        "some viewpoints cannot be reached from the start on the navmesh; see the warnings");
  }
  out.route = std::move(ordered->route);

  // The Plan: viewpoints listed in visiting order.
  for (size_t k = 1; k < tour.order.size(); ++k) {
    out.visiting_order.push_back(tour.order[k] - 1);  // stop k-1 of the selection
  }
  v1::CoverageReport coverage = BuildCoverageReport(bundle, v, ctx);
  out.plan = ViewpointsToPlan(bundle, request.viewpoints.sensor, v, ctx, &out.visiting_order);
  v1::Plan& plan = out.plan;
  plan.mutable_metrics()->set_observable_target_count(coverage.observable_target_count());
  plan.mutable_metrics()->set_observable_coverage_ratio(coverage.observable_coverage_ratio());
  *plan.mutable_coverage() = std::move(coverage);
  plan.set_project_id(request.project_id);
  double driven = 0;
  for (int k = 0; k < plan.viewpoints_size(); ++k) {
    driven += out.route.leg_length_m[k + 1];
    plan.mutable_viewpoints(k)->set_route_index(out.route.waypoint_index[k + 1]);
    plan.mutable_viewpoints(k)->set_route_distance_m(driven);
  }
  for (const auto& p : out.route.points) SetVec(plan.add_route(), p);
  plan.mutable_metrics()->set_path_length_m(out.route.length_m);
  plan.mutable_metrics()->set_mission_time_s(
      MissionTime(out.route.length_m, chosen.size(), request.speed_mps, request.scan_time_s));
  auto* r = plan.mutable_request();
  const auto& vr = request.viewpoints;
  r->set_robot(bundle.manifest.params().robot().name());
  r->set_sensor(vr.sensor.name());
  SetVec(r->mutable_start_requested(), v.start_requested);
  r->set_start_defaulted(v.start_defaulted);
  r->set_selector(SelectorName(vr.selection.selector));
  r->set_min_reward(vr.selection.min_reward);
  r->set_coverage_target(vr.selection.coverage_target);
  if (vr.selection.selector == Selector::kMip) {
    r->set_mip_time_limit_s(vr.selection.mip_time_limit_s);
    r->set_refinement_rounds(static_cast<uint32_t>(std::max(vr.refinement.rounds, 0)));
  }
  r->set_max_lost(vr.selection.max_lost);
  r->set_overlap_factor(vr.candidates.overlap_factor);
  r->set_candidate_spacing_m(vr.candidates.spacing_m);
  for (Check c : vr.visibility.checks) r->add_checks(CheckName(c));
  r->set_occlusion_cull(vr.visibility.cull_samples > 0 && !vr.visibility.checks.empty() &&
                        vr.visibility.checks.back() == Check::kOcclusionEmbree);
  r->set_tsp(TspSolverName(request.tsp.solver));
  r->set_return_to_start(request.tsp.return_to_start);
  r->set_objective(request.objective == Objective::kMissionTime ? "mission_time" : "stops");
  r->set_scan_time_s(request.scan_time_s);
  r->set_speed_mps(request.speed_mps);
  r->set_seed(vr.seed);
  if (request.map_alignment) *r->mutable_map_alignment() = *request.map_alignment;
  ToModelFrame(bundle, plan);
  return out;
}

}  // namespace covplan
