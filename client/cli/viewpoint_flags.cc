#include "client/cli/viewpoint_flags.h"

#include "absl/strings/str_split.h"
#include "client/cli/model_flags.h"
#include "core/model/profile_loader.h"

namespace covplan::cli {

std::shared_ptr<ViewpointFlags> AddViewpointFlags(CLI::App& app) {
  auto o = std::make_shared<ViewpointFlags>();
  auto& rq = o->request;
  app.add_option("--start", o->start,
                 "robot start x,y,z (default: centre of the largest walkable region)");
  app.add_option("--sensor", o->sensor,
                 "sensor profile name (data/sensors/) or JSON file (default: the robot's)");
  app.add_option("--selector", o->selector, "greedy, greedy_no_redundancy or probabilistic")
      ->capture_default_str();
  app.add_option("--min-reward", rq.selection.min_reward,
                 "stop when no candidate covers this many new targets (paper: 100)")
      ->capture_default_str();
  app.add_option("--max-lost", rq.selection.max_lost,
                 "greedy_no_redundancy: drop a viewpoint covering at most this many targets alone")
      ->capture_default_str();
  app.add_option("--lambda", rq.selection.lambda, "probabilistic: rate of the rank distribution")
      ->capture_default_str();
  app.add_option("--repetitions", rq.selection.repetitions, "probabilistic: runs, best kept")
      ->capture_default_str();
  app.add_option("--overlap", rq.candidates.overlap_factor,
                 "orientations per position n: N = ceil(n*360/fov_h); 0 = the mount's only")
      ->capture_default_str();
  app.add_option("--spacing", rq.candidates.spacing_m,
                 "candidate count = reachable area / spacing², m")
      ->capture_default_str();
  app.add_option("--min-candidates", rq.candidates.min_count, "at least this many positions")
      ->capture_default_str();
  app.add_option("--checks", o->checks,
                 "visibility chain, comma separated, cheapest first (default: "
                 "range_fov,backface_normal,self_mask,occlusion_embree; also backface_sdf, "
                 "backface_sdf_components, occlusion_octomap)");
  app.add_option("--seed", rq.seed, "seed of candidates, selection and TSP")->capture_default_str();
  return o;
}

absl::StatusOr<ViewpointRequest> ToViewpointRequest(const ViewpointFlags& o,
                                                    const ModelBundle& bundle) {
  ViewpointRequest request = o.request;
  if (!o.start.empty()) {
    std::vector<double> v;
    if (!ParseDoubles(o.start, 3, v)) {
      return absl::InvalidArgumentError("--start needs x,y,z (metres)");
    }
    request.start = Eigen::Vector3f(v[0], v[1], v[2]);
  }
  auto selector = ParseSelector(o.selector);
  if (!selector.ok()) return selector.status();
  request.selection.selector = *selector;
  if (!o.checks.empty()) {
    request.visibility.checks.clear();
    for (auto name : absl::StrSplit(o.checks, ',')) {
      auto check = ParseCheck(std::string(name));
      if (!check.ok()) return check.status();
      request.visibility.checks.push_back(*check);
    }
  }
  std::string sensor_name = o.sensor;
  if (sensor_name.empty()) sensor_name = bundle.manifest.params().robot().default_sensor();
  if (sensor_name.empty()) sensor_name = "vlp16";
  auto sensor = LoadSensorProfile(sensor_name);
  if (!sensor.ok()) return sensor.status();
  request.sensor = *sensor;
  return request;
}

}  // namespace covplan::cli
