#include "core/plan/plan_options.h"

#include <cmath>

#include "absl/strings/str_format.h"
#include "core/model/profile_loader.h"

namespace covplan {

absl::StatusOr<PlanRequest> ToPlanRequest(const v1::PlanOptions& o, const ModelBundle& bundle) {
  PlanRequest r;
  ViewpointRequest& v = r.viewpoints;
  if (o.has_start()) {
    const Eigen::Vector3d s(o.start().x(), o.start().y(), o.start().z());
    if (!s.allFinite()) return absl::InvalidArgumentError("options.start must be finite");
    v.start = s.cast<float>();
  }
  std::string sensor = o.sensor();
  if (sensor.empty()) sensor = bundle.manifest.params().robot().default_sensor();
  if (sensor.empty()) sensor = "vlp16";
  auto profile = LoadSensorProfile(sensor);
  if (!profile.ok()) {
    return absl::InvalidArgumentError("options.sensor: " + std::string(profile.status().message()));
  }
  v.sensor = *profile;
  if (!o.selector().empty()) {
    auto s = ParseSelector(o.selector());
    if (!s.ok())
      return absl::InvalidArgumentError("options.selector: " + std::string(s.status().message()));
    v.selection.selector = *s;
  }
  if (o.has_min_reward()) v.selection.min_reward = o.min_reward();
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
  if (o.checks_size() > 0) {
    v.visibility.checks.clear();
    for (const auto& name : o.checks()) {
      auto c = ParseCheck(name);
      if (!c.ok())
        return absl::InvalidArgumentError("options.checks: " + std::string(c.status().message()));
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
  return r;
}

}  // namespace covplan
