// covplan-robot simulate: a simulated robot driving a plan through ExecutionService. It drives
// along the path the server sends at --speed m/s, streams its pose every 0.1 s of simulated
// time (10 Hz; --time-scale runs faster than real time), injects the obstacles of a scenario
// file when their time comes, prints the server's events, and exits 0 only when the mission
// ended with DONE.
//
// Scenario file: one obstacle event per line, "t_s x y z" (an obstacle point seen at t_s).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <sstream>
#include <thread>

#include "client/remote/connection_flags.h"
#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"

namespace {

struct Obstacle {
  double t_s;
  double x, y, z;
};

const char* KindName(covplan::v1::ExecutionEvent::Kind k) {
  return covplan::v1::ExecutionEvent::Kind_Name(k).c_str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"covplan-robot: the robot side of covplan execution monitoring"};
  app.require_subcommand(1);
  auto* sim = app.add_subcommand("simulate", "drive a simulated robot along a planned job");
  std::string server, job, scenario;
  double speed = 1.0, time_scale = 1.0, max_time_s = 3600;
  bool quiet = false;
  sim->add_option("--server", server, "covplan-server host:port")->required();
  sim->add_option("--job", job, "the SUCCEEDED planning job, projects/P/jobs/J")->required();
  sim->add_option("--speed", speed, "driving speed, m/s")->capture_default_str();
  sim->add_option("--scenario", scenario, "obstacle file: lines 't_s x y z'");
  sim->add_option("--time-scale", time_scale, "simulated seconds per real second")
      ->capture_default_str();
  sim->add_option("--max-time", max_time_s, "give up after this many simulated seconds");
  sim->add_flag("--quiet,-q", quiet, "print only the summary");
  covplan::remote::ConnectionOptions connection;
  covplan::remote::AddConnectionFlags(*sim, connection);
  CLI11_PARSE(app, argc, argv);

  std::vector<Obstacle> obstacles;
  if (!scenario.empty()) {
    std::ifstream in(scenario);
    if (!in) {
      std::fprintf(stderr, "covplan-robot: cannot read %s\n", scenario.c_str());
      return 2;
    }
    for (std::string line; std::getline(in, line);) {
      std::istringstream s(line);
      Obstacle o;
      if (line.empty() || line[0] == '#') continue;
      if (s >> o.t_s >> o.x >> o.y >> o.z) obstacles.push_back(o);
    }
  }
  covplan::robot::RobotSession session(server, job, connection);
  covplan::robot::PathFollower robot;
  bool done = false;
  int records = 0, skipped = 0, replans = 0;
  uint32_t confirmed = 0;
  size_t next_obstacle = 0;
  std::deque<int> captured;  // RECORDs whose (simulated) data is captured, to confirm
  for (double t = 0; t < max_time_s && (!done || !captured.empty()); t += 0.1) {
    covplan::v1::RobotUpdate u;
    if (robot.have_pose()) *u.mutable_position() = robot.pose();
    if (!captured.empty()) {
      u.set_event(covplan::v1::RobotUpdate::DATA_RECORDED);
      u.set_recorded_waypoint(captured.front());
      captured.pop_front();
    }
    while (next_obstacle < obstacles.size() && obstacles[next_obstacle].t_s <= t) {
      auto* p = u.add_obstacle_points();
      p->set_x(obstacles[next_obstacle].x);
      p->set_y(obstacles[next_obstacle].y);
      p->set_z(obstacles[next_obstacle].z);
      ++next_obstacle;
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
      skipped += e.kind() == covplan::v1::ExecutionEvent::WAYPOINT_SKIPPED;
      done |= e.kind() == covplan::v1::ExecutionEvent::DONE;
      if (!quiet && e.kind() != covplan::v1::ExecutionEvent::PROGRESS) {
        std::printf("t=%6.1f s  %-16s waypoint %d %s\n", t, KindName(e.kind()), e.waypoint(),
                    e.reason().c_str());
      }
    }
    robot.Advance(speed * 0.1);  // drive 0.1 s along the path
    std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int64_t>(1e5 / time_scale)));
  }
  std::printf("%s: %d recorded, %u confirmed, %d skipped, %d replans, session %s\n",
              done ? "DONE" : "NOT DONE", records, confirmed, skipped, replans,
              session.session_id().c_str());
  return done ? 0 : 1;
}
