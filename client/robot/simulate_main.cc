// covplan-robot simulate: a simulated robot driving a plan through ExecutionService. It drives
// along the path the server sends at --speed m/s, streams its pose every 0.1 s of simulated
// time (10 Hz; --time-scale runs faster than real time), injects the obstacles of a scenario
// file, confirms every RECORD with DATA_RECORDED, and prints the server's events.
//
// Scenario file, one obstacle a line ('#' starts a comment):
//   t_s x y z                    an obstacle point seen at time t_s
//   box t_s x y z sx sy sz       a box standing at (x, y, z) (the centre of its bottom), sx by
//                                sy, sz high, there from t_s: the robot's lidar reports its
//                                sides within --sensor-range (each point again every second),
//                                and the robot cannot drive into it (it reports STUCK instead)
//
// The summary says how many stops were recorded, skipped and moved. With --model (the
// building file and the conversion flags of `covplan plan`), the simulator also computes on
// its own which stops the boxes leave reachable (core/execution/obstacle_truth.h) and checks
// the server against it.
//
// Exit status: 0 when the mission ended DONE and every skipped stop was truly cut off (or none
// was skipped); 1 when it did not end, or a stop that a path could have reached was skipped;
// 2 for bad arguments; 3 when stops were skipped and no --model was given to check them.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "client/cli/model_flags.h"
#include "client/flags/flags.h"
#include "client/remote/connection_flags.h"
#include "client/remote/remote_client.h"
#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "core/execution/obstacle_truth.h"
#include "core/util/vec3_proto.h"

namespace {

struct Obstacle {
  double t_s;
  double x, y, z;
};

struct TimedBox {
  double t_s;
  covplan::BoxObstacle box;
  std::vector<Eigen::Vector3f> sides;
  std::vector<double> reported_s;  // simulated time each side point was last reported; < 0: never
};

const char* KindName(covplan::v1::ExecutionEvent::Kind k) {
  return covplan::v1::ExecutionEvent::Kind_Name(k).c_str();
}

// Reads the scenario file; false (and a message) on a line that is neither form.
bool ReadScenario(const std::string& path, std::vector<Obstacle>& points,
                  std::vector<TimedBox>& boxes) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "covplan-robot: cannot read %s\n", path.c_str());
    return false;
  }
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::istringstream s(line);
    if (line.rfind("box", 0) == 0) {
      std::string word;
      TimedBox b;
      double x, y, z, sx, sy, sz;
      if (!(s >> word >> b.t_s >> x >> y >> z >> sx >> sy >> sz) || sx <= 0 || sy <= 0 || sz <= 0) {
        std::fprintf(stderr, "covplan-robot: %s:%d: want 'box t_s x y z sx sy sz' (sizes > 0)\n",
                     path.c_str(), n);
        return false;
      }
      b.box.lo = Eigen::Vector3f(x - sx / 2, y - sy / 2, z);
      b.box.hi = Eigen::Vector3f(x + sx / 2, y + sy / 2, z + sz);
      b.sides = covplan::BoxSides(b.box);
      b.reported_s.assign(b.sides.size(), -1);
      boxes.push_back(std::move(b));
      continue;
    }
    Obstacle o;
    if (!(s >> o.t_s >> o.x >> o.y >> o.z)) {
      std::fprintf(stderr, "covplan-robot: %s:%d: want 't_s x y z' or 'box ...'\n", path.c_str(),
                   n);
      return false;
    }
    points.push_back(o);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  covplan::flags::Program program("covplan-robot: the robot side of covplan execution monitoring");
  program.root().RequireSubcommand();
  covplan::flags::Command sim =
      program.Subcommand("simulate", "drive a simulated robot along a planned job");
  std::string server, job, scenario;
  double speed = 1.0, time_scale = 1.0, max_time_s = 3600, sensor_range_m = 4.0;
  bool quiet = false;
  sim.Option("--server", server, "covplan-server host:port").Required();
  sim.Option("--job", job, "the SUCCEEDED planning job, projects/P/jobs/J").Required();
  sim.Option("--speed", speed, "driving speed, m/s").ShowDefault();
  sim.Option("--scenario", scenario, "obstacle file: lines 't_s x y z' or 'box ...'");
  sim.Option("--sensor-range", sensor_range_m, "how far the lidar sees the boxes, m").ShowDefault();
  sim.Option("--time-scale", time_scale, "simulated seconds per real second").ShowDefault();
  sim.Option("--max-time", max_time_s, "give up after this many simulated seconds");
  sim.Flag("--quiet,-q", quiet, "print only the summary");
  covplan::remote::ConnectionOptions connection;
  covplan::remote::AddConnectionFlags(sim, connection);
  auto model = covplan::cli::AddModelFlags(sim, /*model_as_option=*/true);
  if (const int code = program.Parse(argc, argv); code >= 0) return code;

  std::vector<Obstacle> obstacles;
  std::vector<TimedBox> boxes;
  if (!scenario.empty() && !ReadScenario(scenario, obstacles, boxes)) return 2;
  // The model for the truth at the end, loaded (converted in a child) before any gRPC thread.
  covplan::Context ctx;
  std::optional<absl::StatusOr<covplan::CachedBundle>> bundle;
  if (!model->model.empty()) {
    bundle = covplan::cli::LoadModel(*model, ctx);
    if (!bundle->ok()) {
      std::fprintf(stderr, "covplan-robot: %s\n", std::string(bundle->status().message()).c_str());
      return 2;
    }
  }
  covplan::robot::RobotSession session(server, job, connection);
  covplan::robot::PathFollower robot;
  bool done = false, stuck = false;
  int records = 0, skipped = 0, moved = 0, replans = 0;
  std::vector<int> skipped_stops;
  uint32_t confirmed = 0;
  size_t next_obstacle = 0;
  std::deque<int> captured;  // RECORDs whose (simulated) data is captured, to confirm
  const int64_t start_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
  for (double t = 0; t < max_time_s && (!done || !captured.empty()); t += 0.1) {
    covplan::v1::RobotUpdate u;
    // Simulated time, so the server's obstacle expiry runs on the mission's clock.
    u.set_timestamp_unix_ms(start_ms + static_cast<int64_t>(t * 1000));
    if (robot.have_pose()) *u.mutable_position() = robot.pose();
    if (!captured.empty()) {
      u.set_event(covplan::v1::RobotUpdate::DATA_RECORDED);
      u.set_recorded_waypoint(captured.front());
      captured.pop_front();
    } else if (stuck) {
      u.set_event(covplan::v1::RobotUpdate::STUCK);
    }
    while (next_obstacle < obstacles.size() && obstacles[next_obstacle].t_s <= t) {
      auto* p = u.add_obstacle_points();
      p->set_x(obstacles[next_obstacle].x);
      p->set_y(obstacles[next_obstacle].y);
      p->set_z(obstacles[next_obstacle].z);
      ++next_obstacle;
    }
    const Eigen::Vector3f at = covplan::ToVector3f(robot.pose());
    for (auto& b : boxes) {
      if (b.t_s > t || !robot.have_pose()) continue;
      // Each side point in range, again every second (a lidar sees it on every sweep).
      for (size_t i = 0; i < b.sides.size(); ++i) {
        if ((b.reported_s[i] < 0 || t - b.reported_s[i] >= 1.0) &&
            (b.sides[i] - at).head<2>().norm() <= sensor_range_m &&
            std::abs(b.sides[i].z() - at.z()) < 2.0f) {
          covplan::SetVec(u.add_obstacle_points(), b.sides[i]);
          b.reported_s[i] = t;
        }
      }
    }
    auto events = session.Send(u);
    if (!events.ok()) {
      std::fprintf(stderr, "covplan-robot: %s\n", std::string(events.status().message()).c_str());
      return 1;
    }
    for (const auto& e : *events) {
      robot.Take(e);
      replans += e.kind() == covplan::v1::ExecutionEvent::REPLANNED;
      if (e.kind() == covplan::v1::ExecutionEvent::RECORD) {
        ++records;
        captured.push_back(e.waypoint());
      }
      if (e.kind() == covplan::v1::ExecutionEvent::PROGRESS) confirmed = e.waypoints_confirmed();
      if (e.kind() == covplan::v1::ExecutionEvent::WAYPOINT_SKIPPED) {
        ++skipped;
        skipped_stops.push_back(e.waypoint());
      }
      moved += e.kind() == covplan::v1::ExecutionEvent::WAYPOINT_MOVED;
      done |= e.kind() == covplan::v1::ExecutionEvent::DONE;
      if (!quiet && e.kind() != covplan::v1::ExecutionEvent::PROGRESS) {
        std::printf("t=%6.1f s  %-16s waypoint %d %s\n", t, KindName(e.kind()), e.waypoint(),
                    e.reason().c_str());
      }
    }
    // Drive 0.1 s along the path, unless that runs into a box: then STUCK on the next update.
    covplan::robot::PathFollower next = robot;
    next.Advance(speed * 0.1);
    stuck = false;
    for (const auto& b : boxes) {
      stuck |= b.t_s <= t && b.box.Contains(covplan::ToVector3f(next.pose()));
    }
    if (!stuck) robot = next;
    std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int64_t>(1e5 / time_scale)));
  }
  std::printf("%s: %d recorded, %u confirmed, %d skipped, %d moved, %d replans, session %s\n",
              done ? "DONE" : "NOT DONE", records, confirmed, skipped, moved, replans,
              session.session_id().c_str());
  if (!done) return 1;
  if (skipped == 0) return 0;
  if (model->model.empty()) {
    std::printf("reachable: not checked (give --model to check the skipped stops)\n");
    return 3;
  }
  // The truth: a fresh navmesh of the building with the boxes, computed here.
  covplan::remote::RemoteClient client(server, connection);
  auto plan = client.GetPlan(job);
  if (!plan.ok()) {
    std::fprintf(stderr, "covplan-robot: %s\n", std::string(plan.status().message()).c_str());
    return 1;
  }
  std::vector<covplan::BoxObstacle> solids;
  for (const auto& b : boxes) solids.push_back(b.box);
  auto reachable = covplan::ReachableWithBoxes((*bundle)->bundle, *plan, solids, 0.3f, ctx);
  if (!reachable.ok()) {
    std::fprintf(stderr, "covplan-robot: %s\n", std::string(reachable.status().message()).c_str());
    return 1;
  }
  int reachable_count = 0, wrongly_skipped = 0;
  for (char r : *reachable) reachable_count += r;
  for (int k : skipped_stops) {
    if (k >= 0 && k < static_cast<int>(reachable->size()) && (*reachable)[k]) {
      ++wrongly_skipped;
      std::printf("skipped waypoint %d was reachable\n", k);
    }
  }
  std::printf("reachable: %d of %d stops with the boxes; %d skipped of them\n", reachable_count,
              plan->viewpoints_size(), wrongly_skipped);
  return wrongly_skipped == 0 ? 0 : 1;
}
