#include "client/cli/viewpoint_flags.h"

#include "absl/strings/str_split.h"
#include "client/cli/model_flags.h"

namespace covplan::cli {

std::shared_ptr<ViewpointFlags> AddViewpointFlags(flags::Command app, bool with_route) {
  auto o = std::make_shared<ViewpointFlags>();
  app.Option("--start", o->start,
             "robot start x,y,z (default: centre of the largest walkable region)");
  app.Option("--sensor", o->sensor,
             "sensor profile name (data/sensors/) or JSON file (default: the robot's)");
  app.Option("--selector", o->selector,
             "mip (the fewest viewpoints at the coverage target, with a lower bound; COIN-OR "
             "CBC), greedy (paper), greedy_no_redundancy or probabilistic (default: mip; greedy "
             "when --min-reward is given or --coverage is 0)");
  o->min_reward_flag = app.Option("--min-reward", o->min_reward,
                                  "greedy selectors: stop when no candidate covers this many new "
                                  "targets (paper: 100)")
                           .ShowDefault();
  app.Option("--coverage,--coverage-target", o->coverage_target,
             "share of what the robot can see to cover: mip covers it with the fewest "
             "viewpoints; the greedy selectors add viewpoints past the minimum reward until it "
             "is covered (0: stop at the minimum reward, as the paper)")
      .Range(0.0, 1.0)
      .ShowDefault();
  app.Option("--mip-time-limit", o->mip_time_limit_s,
             "mip: seconds for its local searches and the integer program together (a plan "
             "stopped by it may depend on the machine's speed)")
      .Range(0.1, 86400.0)
      .ShowDefault();
  app.Option("--refine-rounds", o->refinement_rounds,
             "mip: rounds of candidates added on rings around quick covers' stops before it "
             "solves (scored only on the targets the grid sees; 0: the grid alone; their time is "
             "on top of --mip-time-limit)")
      .Range(0.0, 8.0)
      .ShowDefault();
  app.Option("--max-lost", o->max_lost,
             "greedy_no_redundancy: drop a viewpoint covering at most this many targets alone")
      .ShowDefault();
  app.Option("--overlap", o->overlap,
             "orientations per position n: N = ceil(n*360/fov_h); 0 = the mount's only")
      .ShowDefault();
  app.Option("--spacing", o->spacing, "candidate count = reachable area / spacing², m")
      .ShowDefault();
  app.Option("--checks", o->checks,
             "visibility chain, comma separated, cheapest first (default: "
             "range_fov,backface_normal,self_mask,occlusion_embree; also backface_sdf, "
             "backface_sdf_components, occlusion_octomap)");
  app.Flag("--exact-occlusion", o->exact_occlusion,
           "trace every target in range (default: cells of targets whose sample rays are all "
           "blocked well before them are left out; slower, within 0.1 % of the pairs)");
  app.Option("--seed", o->seed, "seed of candidates, selection and TSP").ShowDefault();
  app.Option("--max-candidate-target-pairs", o->max_candidate_target_pairs,
             "refuse a plan whose reward stage would test more candidate-target pairs than "
             "this (candidates x targets within the sensor's range, estimated first; the "
             "server's default limit); 0 = no limit")
      .Range(0.0, 1e300)
      .ShowDefault();
  if (with_route) {
    app.Option("--objective", o->objective,
               "stops (the selector's answer) or mission_time (then stops are moved to nearby "
               "candidates or dropped while the coverage holds and the route gets shorter; the "
               "mission time route / speed + stops x scan time is reported either way)")
        .ShowDefault();
    app.Option("--scan-time", o->scan_time_s,
               "seconds per stop for the mission time (default: the sensor's scan_time_s)")
        .Range(0.0, 86400.0);
    app.Option("--speed", o->speed_mps,
               "driving speed for the mission time, m/s (default: the robot's speed_mps, else 1)")
        .Range(0.01, 100.0);
    app.Option("--tsp", o->tsp, "waypoint order solver: ils, mst_sa (paper) or exact (<= 12)")
        .ShowDefault();
    app.Flag("--return-to-start", o->return_to_start, "close the route back at the start");
    app.Option("--map-frame", o->map_frame,
               "write the robot-stack exports (nav2 waypoints, occupancy maps, stops.csv, "
               "stops.geojson) in this robot map frame, e.g. map (default: the plan's frame)");
    app.Option("--map-alignment", o->map_alignment,
               "with --map-frame: x,y,z,yaw_deg taking the plan's frame to the map's: a point p "
               "is R_z(yaw) p + (x, y, z) on the map (default 0,0,0,0)");
  }
  return o;
}

absl::StatusOr<v1::PlanOptions> ToPlanOptions(const ViewpointFlags& f) {
  v1::PlanOptions o;
  if (!f.start.empty()) {
    std::vector<double> v;
    if (!ParseDoubles(f.start, 3, v)) {
      return absl::InvalidArgumentError("--start needs x,y,z (metres)");
    }
    o.mutable_start()->set_x(v[0]);
    o.mutable_start()->set_y(v[1]);
    o.mutable_start()->set_z(v[2]);
  }
  o.set_sensor(f.sensor);
  o.set_selector(f.selector);
  if (f.min_reward_flag.has_value() && f.min_reward_flag->given()) o.set_min_reward(f.min_reward);
  o.set_coverage_target(f.coverage_target);
  o.set_mip_time_limit_s(f.mip_time_limit_s);
  o.set_refinement_rounds(f.refinement_rounds);
  o.set_objective(f.objective);
  if (f.scan_time_s >= 0) o.set_scan_time_s(f.scan_time_s);
  if (f.speed_mps > 0) o.set_speed_mps(f.speed_mps);
  o.set_max_lost(f.max_lost);
  o.set_overlap_factor(f.overlap);
  o.set_candidate_spacing_m(f.spacing);
  if (!f.checks.empty()) {
    for (auto name : absl::StrSplit(f.checks, ',')) o.add_checks(std::string(name));
  }
  if (f.exact_occlusion) o.set_occlusion_cull(false);
  o.set_tsp(f.tsp);
  o.set_return_to_start(f.return_to_start);
  o.set_seed(f.seed);
  if (!f.map_alignment.empty() && f.map_frame.empty()) {
    return absl::InvalidArgumentError("--map-alignment needs --map-frame (the map's frame name)");
  }
  if (!f.map_frame.empty()) {
    v1::MapAlignment* a = o.mutable_map_alignment();
    a->set_frame_id(f.map_frame);
    if (!f.map_alignment.empty()) {
      std::vector<double> v;
      if (!ParseDoubles(f.map_alignment, 4, v)) {
        return absl::InvalidArgumentError("--map-alignment needs x,y,z,yaw_deg (metres, degrees)");
      }
      a->mutable_translation()->set_x(v[0]);
      a->mutable_translation()->set_y(v[1]);
      a->mutable_translation()->set_z(v[2]);
      a->set_yaw_deg(v[3]);
    }
  }
  return o;
}

absl::Status CheckLocalPlanSize(const ViewpointFlags& flags, const PlanRequest& request,
                                const ModelBundle& bundle) {
  auto estimate = EstimatePlan(request, bundle);
  if (!estimate.ok()) return estimate.status();
  return CheckPlanSize(*estimate, flags.max_candidate_target_pairs,
                       "--max-candidate-target-pairs, 0 for none",
                       "a larger --spacing or a smaller target");
}

}  // namespace covplan::cli
