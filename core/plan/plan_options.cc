#include "core/plan/plan_options.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_export.h"
#include "core/viewpoints/candidate_generator.h"
#include "core/viewpoints/target_grid.h"

namespace covplan {

absl::StatusOr<PlanRequest> ToPlanRequest(const v1::PlanOptions& o, const ModelBundle& bundle,
                                          bool profile_names_only) {
  PlanRequest r;
  ViewpointRequest& v = r.viewpoints;
  if (o.has_start()) {
    const Eigen::Vector3d s(o.start().x(), o.start().y(), o.start().z());
    if (!s.allFinite()) return absl::InvalidArgumentError("options.start must be finite");
    // Given in the model frame; planned in the bundle's (plan_export.h, OriginOffset).
    v.start = (s - OriginOffset(bundle)).cast<float>();
  }
  if (o.has_custom_sensor()) {
    if (auto s = ValidateSensorProfile(o.custom_sensor()); !s.ok()) {
      return absl::InvalidArgumentError("options.custom_sensor: " + std::string(s.message()));
    }
    v.sensor = o.custom_sensor();
  } else {
    std::string sensor = o.sensor();
    if (sensor.empty()) sensor = bundle.manifest.params().robot().default_sensor();
    if (sensor.empty()) sensor = "vlp16";
    if (profile_names_only && !IsProfileName(sensor)) {
      return absl::InvalidArgumentError(
          "options.sensor must be a profile name like vlp16 or camera360, not a path; give "
          "options.custom_sensor for another sensor");
    }
    auto profile = LoadSensorProfile(sensor);
    if (!profile.ok()) {
      // A service names no server paths in its answers.
      return absl::InvalidArgumentError(
          profile_names_only ? "options.sensor: no sensor profile '" + sensor + "' on this server"
                             : "options.sensor: " + std::string(profile.status().message()));
    }
    v.sensor = *profile;
  }
  if (!o.selector().empty()) {
    auto s = ParseSelector(o.selector());
    if (!s.ok())
      return absl::InvalidArgumentError("options.selector: " + std::string(s.status().message()));
    v.selection.selector = *s;
  }
  if (o.has_min_reward()) v.selection.min_reward = o.min_reward();
  v.selection.coverage_target = kDefaultCoverageTarget;
  if (o.has_coverage_target()) {
    if (!(o.coverage_target() >= 0 && o.coverage_target() <= 1)) {
      return absl::InvalidArgumentError("options.coverage_target must be in [0, 1]");
    }
    v.selection.coverage_target = o.coverage_target();
  }
  if (o.has_mip_time_limit_s()) {
    if (!(o.mip_time_limit_s() > 0) || !(o.mip_time_limit_s() <= 86400)) {
      return absl::InvalidArgumentError("options.mip_time_limit_s must be in (0, 86400] seconds");
    }
    v.selection.mip_time_limit_s = o.mip_time_limit_s();
  }
  if (o.selector().empty()) {
    // The fewest stops by default; the paper's greedy when the request speaks its language (a
    // minimum reward, or no coverage target).
    v.selection.selector =
        o.has_min_reward() || v.selection.coverage_target == 0 ? Selector::kGreedy : Selector::kMip;
  }
  if (o.has_refinement_rounds()) {
    if (o.refinement_rounds() > 8) {
      return absl::InvalidArgumentError("options.refinement_rounds must be in [0, 8]");
    }
    v.refinement.rounds = static_cast<int>(o.refinement_rounds());
  }
  if (o.has_map_alignment()) {
    const v1::MapAlignment& a = o.map_alignment();
    const std::string& f = a.frame_id();
    const bool frame_ok =
        !f.empty() && f.size() <= 100 && std::all_of(f.begin(), f.end(), [](char c) {
          return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/' || c == '-';
        });
    if (!frame_ok) {
      return absl::InvalidArgumentError(
          "options.map_alignment.frame_id must be a frame name like map or site/map: 1-100 "
          "letters, digits, '_', '/' or '-'");
    }
    const auto& t = a.translation();
    // 10,000 km: any map on the earth; farther, the turned occupancy maps lose their metres.
    constexpr double kMaxTranslationM = 1e7;
    const auto near = [](double v) { return std::isfinite(v) && std::abs(v) <= kMaxTranslationM; };
    if (!near(t.x()) || !near(t.y()) || !near(t.z()) || !std::isfinite(a.yaw_deg())) {
      return absl::InvalidArgumentError(
          "options.map_alignment: translation must be within 1e7 m on each axis and yaw_deg "
          "finite");
    }
    r.map_alignment = a;
  }
  if (o.objective().empty() || o.objective() == "stops") {
    r.objective = Objective::kStops;
  } else if (o.objective() == "mission_time") {
    r.objective = Objective::kMissionTime;
  } else {
    return absl::InvalidArgumentError("options.objective: unknown objective '" + o.objective() +
                                      "' (known: stops, mission_time)");
  }
  r.scan_time_s = o.has_scan_time_s() ? o.scan_time_s() : v.sensor.scan_time_s();
  const double robot_speed = bundle.manifest.params().robot().speed_mps();
  r.speed_mps = o.has_speed_mps() ? o.speed_mps() : (robot_speed > 0 ? robot_speed : 1.0);
  if (!(r.scan_time_s >= 0) || !std::isfinite(r.scan_time_s)) {
    return absl::InvalidArgumentError("options.scan_time_s must be >= 0 (seconds per stop)");
  }
  if (!(r.speed_mps > 0) || !std::isfinite(r.speed_mps)) {
    return absl::InvalidArgumentError("options.speed_mps must be > 0");
  }
  if (o.max_lost() != 0) v.selection.max_lost = o.max_lost();
  if (!std::isfinite(o.overlap_factor()) || o.overlap_factor() < 0) {
    return absl::InvalidArgumentError("options.overlap_factor must be >= 0");
  }
  v.candidates.overlap_factor = o.overlap_factor();
  if (o.candidate_spacing_m() != 0) {
    if (!(o.candidate_spacing_m() > 0) || !std::isfinite(o.candidate_spacing_m())) {
      return absl::InvalidArgumentError("options.candidate_spacing_m must be > 0");
    }
    v.candidates.spacing_m = o.candidate_spacing_m();
  }
  if (o.has_occlusion_cull() && !o.occlusion_cull()) v.visibility.cull_samples = 0;
  if (o.checks_size() > 0) {
    v.visibility.checks.clear();
    if (o.checks_size() > kCheckCount) {
      return absl::InvalidArgumentError(
          absl::StrFormat("options.checks lists %d checks; there are %d, each at most once",
                          o.checks_size(), kCheckCount));
    }
    for (const auto& name : o.checks()) {
      auto c = ParseCheck(name);
      if (!c.ok())
        return absl::InvalidArgumentError("options.checks: " + std::string(c.status().message()));
      if (std::find(v.visibility.checks.begin(), v.visibility.checks.end(), *c) !=
          v.visibility.checks.end()) {
        return absl::InvalidArgumentError("options.checks: '" + name +
                                          "' is listed twice (each check at most once)");
      }
      v.visibility.checks.push_back(*c);
    }
  }
  v.seed = o.seed();
  if (!o.tsp().empty()) {
    auto t = ParseTspSolver(o.tsp());
    if (!t.ok())
      return absl::InvalidArgumentError("options.tsp: " + std::string(t.status().message()));
    r.tsp.solver = *t;
  }
  r.tsp.return_to_start = o.return_to_start();
  // Checked here, not when selecting: a job that is queued can run.
  if (o.has_min_reward() && v.selection.min_reward > bundle.targets.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "options.min_reward %d is more than the model's %d target points: no viewpoint could be "
        "chosen",
        v.selection.min_reward, bundle.targets.size()));
  }
  if (v.selection.selector == Selector::kGreedyNoRedundancy &&
      v.selection.max_lost >= v.selection.min_reward) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "options.max_lost (%d) must be below options.min_reward (%d) for greedy_no_redundancy, "
        "or every new viewpoint would be dropped as redundant at once",
        v.selection.max_lost, v.selection.min_reward));
  }
  return r;
}

absl::StatusOr<PlanEstimate> EstimatePlan(const PlanRequest& request, const ModelBundle& bundle) {
  const ViewpointRequest& v = request.viewpoints;
  PlanEstimate e;
  if (v.start) {
    e.start = *v.start;
  } else {
    auto start = DefaultStart(bundle);
    if (!start.ok()) return start.status();
    e.start = *start;
  }
  const SensorModel sensor = ToSensorModel(v.sensor);
  auto count = CountCandidates(bundle, e.start, v.candidates, sensor);
  if (!count.ok()) return count.status();
  e.candidates = count->candidates();
  if (v.selection.selector == Selector::kMip) {
    e.candidates += MaxRefinedCandidates(v.refinement, e.candidates);
  }
  e.targets_in_range = static_cast<double>(bundle.targets.size());
  const std::vector<NavPoint> positions = bundle.navmesh->SampleByArea(
      count->reachable, std::min<size_t>(256, count->position_count), /*seed=*/0);
  if (!positions.empty() && !bundle.targets.empty()) {
    // Targets per 2 m cell (coarser for a model spread over kilometres).
    const TargetGrid grid = TargetGrid::Over(bundle.targets, 2.0, 4e6);
    std::vector<uint32_t> cells(grid.cell_count(), 0);
    for (const auto& t : bundle.targets) ++cells[grid.CellOf(t.position)];
    const auto r = static_cast<float>(sensor.max_range_m);
    const Pose3 mount = MountPose(bundle.manifest.params().robot());
    double sum = 0;
    for (const Candidate& c : CandidatesAt(bundle, positions, 1, mount)) {
      grid.ForEachCellWithin(c.sensor.position, r, [&](size_t cell) { sum += cells[cell]; });
    }
    e.targets_in_range = sum / positions.size();
  }
  e.candidate_target_pairs = static_cast<double>(e.candidates) * e.targets_in_range;
  return e;
}

absl::Status CheckPlanSize(const PlanEstimate& estimate, double max_pairs,
                           std::string_view limit_flag, std::string_view smaller) {
  if (!(max_pairs > 0) || estimate.candidate_target_pairs <= max_pairs) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrFormat(
      "the request would test %.3g candidate-target pairs (%d candidates x %.0f target points "
      "within the sensor's range of each, on average), more than the limit of %.3g (%s); use %s, "
      "or raise the limit",
      estimate.candidate_target_pairs, estimate.candidates, estimate.targets_in_range, max_pairs,
      limit_flag, smaller));
}

}  // namespace covplan
