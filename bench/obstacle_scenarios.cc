// obstacle_scenarios: execution monitoring with obstacles, against an independent truth.
// For each building (the generated artificial building and the shared models: the duplex
// without doors, the small house, the Willow Garage office) the plan of the spot robot with the
// vlp16 lidar, then seeded scenarios of 1 to 3 boxes (0.2-1.0 m a side, 0.3-1.0 m high) put on
// the route or beside it (up to 1.2 m off), standing on flat free floor (their footprint on the
// plan's navmesh, so never in a wall or on a stair). For each scenario:
//   truth: ReachableWithBoxes (core/execution/obstacle_truth.h), a fresh navmesh of the
//     building with the boxes added as solids, for a robot one navmesh cell (5 cm) wider than
//     the plan's;
//   run: a simulated robot drives the RouteMonitor's route in 0.1 m steps and reports the box
//     surface points within its sensor range (4 m) as obstacles, as a lidar would; it reports
//     STUCK where its next step would enter a box.
// Printed per building and overall: stops recorded / reachable, the scenarios where a
// reachable stop was not recorded, detour length, replan latency (Apply calls that carried
// obstacles or STUCK) p50/p99, the most events and REPLANNED in one update, and the heap a
// session's monitor takes once obstacles came.
//
//   covplan_obstacle_scenarios [--scenarios 200] [--seed 1] [--cache-dir DIR] [--only NAME]
//
// SCENARIO_ONLY=N runs scenario N alone; SCENARIO_DEBUG=1 prints every event and, for a missed
// stop, where the plan's own path to it leaves the execution navmesh.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/execution/obstacle_truth.h"
#include "core/execution/plan_visibility.h"
#include "core/execution/route_monitor.h"
#include "core/model/bundle_store.h"
#include "core/model/navmesh_builder.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"
#include "core/util/vec3_proto.h"

namespace {

using Clock = std::chrono::steady_clock;
using covplan::MonitorEvent;

using covplan::BoxObstacle;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

struct Totals {
  int scenarios = 0, failed = 0, reachable = 0, recorded_reachable = 0, recorded = 0, skipped = 0,
      moved = 0, collisions = 0, max_events = 0, max_replanned = 0;
  double detour_m = 0;
  std::vector<double> latency_ms;
  void Add(const Totals& o) {
    scenarios += o.scenarios;
    failed += o.failed;
    reachable += o.reachable;
    recorded_reachable += o.recorded_reachable;
    recorded += o.recorded;
    skipped += o.skipped;
    moved += o.moved;
    collisions += o.collisions;
    max_events = std::max(max_events, o.max_events);
    max_replanned = std::max(max_replanned, o.max_replanned);
    detour_m += o.detour_m;
    latency_ms.insert(latency_ms.end(), o.latency_ms.begin(), o.latency_ms.end());
  }
  void Print(const char* name) const {
    std::printf(
        "%-14s %4d scenarios: recorded %d of %d reachable stops (%.2f %%), %d scenario%s short; "
        "%d recorded in all, %d skipped, %d moved, %d collisions; detour %.1f m a scenario; "
        "replan p50 %.2f ms, p99 %.2f ms (%zu replans); at most %d events, %d REPLANNED an "
        "update\n",
        name, scenarios, recorded_reachable, reachable,
        reachable ? 100.0 * recorded_reachable / reachable : 100.0, failed, failed == 1 ? "" : "s",
        recorded, skipped, moved, collisions, scenarios ? detour_m / scenarios : 0.0,
        Percentile(latency_ms, 0.5), Percentile(latency_ms, 0.99), latency_ms.size(), max_events,
        max_replanned);
  }
};

double Length(const std::vector<Eigen::Vector3f>& r) {
  double d = 0;
  for (size_t i = 1; i < r.size(); ++i) d += (r[i] - r[i - 1]).norm();
  return d;
}

Totals RunBuilding(const std::string& name, const covplan::ModelBundle& bundle,
                   const covplan::v1::Plan& plan, const covplan::PlanVisibility& vis, int scenarios,
                   uint64_t seed) {
  Totals t;
  const auto& robot = bundle.manifest.params().robot();
  std::vector<Eigen::Vector3f> planned;
  for (const auto& p : plan.route()) planned.push_back(covplan::ToVector3f(p));
  const double planned_m = Length(planned);
  const Eigen::Vector3f start = planned.front();
  {
    // The execution navmesh without obstacles reaches every stop the plan's navmesh does.
    auto empty = covplan::ObstacleNavMesh::Create(bundle.nav_layers);
    int unreachable = 0;
    if (empty.ok()) {
      const covplan::NavMesh& nav = (*empty)->navmesh();
      auto a = nav.Snap(start, 0.5);
      for (int k = 0; k < plan.viewpoints_size(); ++k) {
        auto b = nav.Snap(planned[plan.viewpoints(k).route_index()], 0.3);
        unreachable += !a.ok() || !b.ok() || !nav.StraightPath(*a, *b).ok();
      }
      std::printf(
          "  %s: execution navmesh of %zu polygons in %zu layers (the plan's: %zu in "
          "%zu tiles); it misses %d of the %d stops\n",
          name.c_str(), nav.polygon_count(), bundle.nav_layers->layer_count(),
          bundle.navmesh->polygon_count(), bundle.navmesh->tile_count(), unreachable,
          plan.viewpoints_size());
    }
  }
  const char* one = std::getenv("SCENARIO_ONLY");
  for (int s = 0; s < scenarios; ++s) {
    std::mt19937_64 rng(seed * 1000003 + s);
    if (one != nullptr && std::atoi(one) != s) continue;
    std::uniform_real_distribution<float> u(0, 1);
    // The boxes: on or beside a random point of the route, away from the start.
    std::vector<BoxObstacle> boxes;
    const int count = 1 + static_cast<int>(u(rng) * 3) % 3;
    for (int b = 0; b < count; ++b) {
      for (int attempt = 0; attempt < 50; ++attempt) {
        const size_t i = 1 + static_cast<size_t>(u(rng) * (planned.size() - 2));
        const Eigen::Vector3f at = planned[i];
        const Eigen::Vector3f dir = (planned[i + 1] - planned[i - 1]).normalized();
        const Eigen::Vector3f across(-dir.y(), dir.x(), 0);
        const float off = u(rng) < 0.5f ? 0.0f : (u(rng) < 0.5f ? -1 : 1) * 1.2f * u(rng);
        const float size = 0.2f + 0.8f * u(rng), height = 0.3f + 0.7f * u(rng);
        const Eigen::Vector3f c = at + off * across;
        if ((c - start).head<2>().norm() < 1.5f) continue;
        // On flat free floor: its corners and centre on the plan's navmesh at one height (a
        // box cannot stand in a wall or on a stair).
        bool flat = true;
        for (const Eigen::Vector3f& d :
             {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(-size / 2, -size / 2, 0),
              Eigen::Vector3f(size / 2, -size / 2, 0), Eigen::Vector3f(-size / 2, size / 2, 0),
              Eigen::Vector3f(size / 2, size / 2, 0)}) {
          auto on = bundle.navmesh->Snap(c + d, 0.3);
          flat &= on.ok() && (on->position - (c + d)).head<2>().norm() < 0.1f &&
                  std::abs(on->position.z() - c.z()) < 0.05f;
        }
        if (!flat) continue;
        boxes.push_back({c - Eigen::Vector3f(size / 2, size / 2, 0),
                         c + Eigen::Vector3f(size / 2, size / 2, height)});
        break;
      }
    }
    // Truth: a fresh navmesh with the boxes (core/execution/obstacle_truth.h).
    covplan::Context quiet;
    auto truth = covplan::ReachableWithBoxes(bundle, plan, boxes, 0.3f, quiet);
    if (!truth.ok()) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), std::string(truth.status().message()).c_str());
      continue;
    }
    const std::vector<char>& reachable = *truth;
    // Run.
    covplan::MonitorOptions mo;
    mo.footprint_width_m = static_cast<float>(robot.footprint_width_m());
    covplan::RouteMonitor m(bundle.nav_layers, plan, mo, vis.Relocation());
    std::vector<char> recorded(plan.viewpoints_size(), 0);
    std::vector<char> reported;
    std::vector<std::vector<Eigen::Vector3f>> surfaces;
    for (const auto& b : boxes) {
      surfaces.push_back(covplan::BoxSides(b));
      reported.resize(reported.size() + surfaces.back().size(), 0);
    }
    Eigen::Vector3f robot_at = start;
    size_t target = 1;
    size_t route_version = m.route().size();
    double driven_m = 0;
    bool done = false;
    int stuck_here = 0;
    for (int step = 0; step < 200000 && !done; ++step) {
      covplan::RobotReport r;
      r.position = robot_at;
      r.time_s = 0.1 * step;
      size_t q = 0;
      for (const auto& surface : surfaces) {
        for (const auto& p : surface) {
          if (!reported[q] && (p - robot_at).head<2>().norm() < 4.0f &&
              std::abs(p.z() - robot_at.z()) < 2.0f) {
            r.obstacle_points.push_back(p);
            reported[q] = 1;
          }
          ++q;
        }
      }
      // The next step along the route: STUCK when it would enter a box.
      const auto& route = m.route();
      if (target >= route.size()) target = route.size() - 1;
      Eigen::Vector3f next = robot_at;
      if (target < route.size()) {
        const Eigen::Vector3f d = route[target] - robot_at;
        next = d.norm() <= 0.1f ? route[target] : Eigen::Vector3f(robot_at + 0.1f * d.normalized());
      }
      bool blocked = false;
      for (const auto& b : boxes) blocked |= b.Contains(next);
      if (blocked) {
        r.stuck = stuck_here++ == 0;
        ++t.collisions;
      }
      if (std::getenv("SCENARIO_TRACE") != nullptr && step % 10 == 0) {
        std::printf("      step %d at (%.2f %.2f) next %d progress %zu target %zu; %zu points\n",
                    step, robot_at.x(), robot_at.y(), m.next_waypoint(), m.progress_index(), target,
                    r.obstacle_points.size());
      }
      const bool measure = !r.obstacle_points.empty() || r.stuck;
      const auto t0 = Clock::now();
      const auto events = m.Apply(r);
      if (measure) {
        t.latency_ms.push_back(
            std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      }
      int replanned = 0;
      static const bool debug = std::getenv("SCENARIO_DEBUG") != nullptr;
      for (const auto& e : events) {
        if (debug) {
          std::printf("    step %d at (%.2f %.2f %.2f) event %d wp %d %s\n", step, robot_at.x(),
                      robot_at.y(), robot_at.z(), e.kind, e.waypoint, e.reason.c_str());
        }
        if (e.kind == MonitorEvent::kRecord) recorded[e.waypoint] = 1;
        if (e.kind == MonitorEvent::kSkipped && debug && m.obstacle_navmesh() != nullptr &&
            t.skipped == 0) {
          const covplan::NavMesh& dyn = m.obstacle_navmesh()->navmesh();
          auto a = dyn.Snap(robot_at, 1.0), b = dyn.Snap(start, 0.5);
          std::printf(
              "    at the first skip: robot snaps %s (%.2f %.2f %.2f), part %zu, joined to "
              "the start: %d\n",
              a.ok() ? "ok" : "no", a.ok() ? a->position.x() : 0.f, a.ok() ? a->position.y() : 0.f,
              a.ok() ? a->position.z() : 0.f, a.ok() ? dyn.ReachableFrom(a->polygon).size() : 0,
              a.ok() && b.ok() ? dyn.Connected(a->polygon, b->polygon) : -1);
        }
        if (e.kind == MonitorEvent::kSkipped && debug && m.obstacle_navmesh() != nullptr) {
          const covplan::NavMesh& dyn = m.obstacle_navmesh()->navmesh();
          const Eigen::Vector3f base =
              covplan::ToVector3f(plan.viewpoints(e.waypoint).base_position());
          auto a = dyn.Snap(robot_at, 1.0), b = dyn.Snap(base, 0.3);
          std::printf(
              "    skipped wp %d base (%.2f %.2f %.2f) snaps %s (%.2f %.2f %.2f), %.2f m "
              "off; joined to the robot: %d\n",
              e.waypoint, base.x(), base.y(), base.z(), b.ok() ? "ok" : "no",
              b.ok() ? b->position.x() : 0.f, b.ok() ? b->position.y() : 0.f,
              b.ok() ? b->position.z() : 0.f, b.ok() ? (b->position - base).head<2>().norm() : 0.f,
              a.ok() && b.ok() ? dyn.Connected(a->polygon, b->polygon) : -1);
        }
        if (e.kind == MonitorEvent::kSkipped) ++t.skipped;
        if (e.kind == MonitorEvent::kMoved) ++t.moved;
        if (e.kind == MonitorEvent::kReplanned) ++replanned;
        if (e.kind == MonitorEvent::kDone) done = true;
      }
      t.max_events = std::max(t.max_events, static_cast<int>(events.size()));
      t.max_replanned = std::max(t.max_replanned, replanned);
      // A new route from the robot (the current leg replanned, or re-ordered) starts at the
      // route point the monitor puts under the robot.
      if (replanned > 0 || m.route().size() != route_version) {
        const size_t p = m.progress_index();
        const size_t stop = m.next_waypoint() < m.waypoint_count()
                                ? m.waypoint_route_index()[m.next_waypoint()]
                                : m.route().size() - 1;
        // As the server's NEXT_WAYPOINT path: from the robot on along the route to the stop.
        if ((m.route()[p] - robot_at).head<2>().norm() < 0.5f) target = std::min(p + 1, stop);
      }
      route_version = m.route().size();
      if (!blocked) {
        driven_m += (next - robot_at).norm();
        robot_at = next;
        stuck_here = 0;
        if (target < m.route().size() && (m.route()[target] - robot_at).norm() < 1e-4f) ++target;
      } else if (stuck_here > 50) {
        break;  // stuck for good
      }
      if (target >= m.route().size() && !done && events.empty() && step > 0) {
        // At the route's end with stops left: the monitor is asked once more with the pose.
        if (++stuck_here > 50) break;
      }
    }
    if (std::getenv("SCENARIO_DEBUG") != nullptr) {
      std::printf("    end at (%.2f %.2f) next %d progress %zu target %zu route %zu:", robot_at.x(),
                  robot_at.y(), m.next_waypoint(), m.progress_index(), target, m.route().size());
      for (size_t i : m.waypoint_route_index()) std::printf(" %zu", i);
      std::printf("\n");
    }
    int rec = 0, reach = 0, rec_reach = 0;
    for (int k = 0; k < plan.viewpoints_size(); ++k) {
      rec += recorded[k];
      reach += reachable[k];
      rec_reach += recorded[k] && reachable[k];
    }
    ++t.scenarios;
    t.reachable += reach;
    t.recorded += rec;
    t.recorded_reachable += rec_reach;
    t.detour_m += driven_m - planned_m;
    if (rec_reach < reach && std::getenv("SCENARIO_DEBUG") != nullptr && m.obstacle_navmesh()) {
      // Where the truth's way to the first missed stop leaves the execution navmesh.
      int k = 0;
      while (k < plan.viewpoints_size() && !(reachable[k] && !recorded[k])) ++k;
      const covplan::NavMesh& dyn = m.obstacle_navmesh()->navmesh();
      auto a = dyn.Snap(robot_at, 1.0);
      auto bb = dyn.Snap(planned[plan.viewpoints(k).route_index()], 0.3);
      std::printf(
          "    missed wp %d at (%.2f %.2f %.2f); robot (%.2f %.2f) snaps %s, stop snaps %s; "
          "robot part %zu polygons, stop in it: %d\n",
          k, planned[plan.viewpoints(k).route_index()].x(),
          planned[plan.viewpoints(k).route_index()].y(),
          planned[plan.viewpoints(k).route_index()].z(), robot_at.x(), robot_at.y(),
          a.ok() ? "ok" : "no", bb.ok() ? "ok" : "no",
          a.ok() ? dyn.ReachableFrom(a->polygon).size() : 0,
          a.ok() && bb.ok() ? dyn.Connected(a->polygon, bb->polygon) : -1);
      {
        auto s0 = dyn.Snap(start, 0.5);
        std::printf("    start snaps %s; start part %zu polygons, stop in it: %d\n",
                    s0.ok() ? "ok" : "no", s0.ok() ? dyn.ReachableFrom(s0->polygon).size() : 0,
                    s0.ok() && bb.ok() ? dyn.Connected(s0->polygon, bb->polygon) : -1);
      }
      // Walk the truth's path from the start to the stop; print where it leaves dyn.
      covplan::Context quiet_truth;
      auto truth_nav = covplan::NavMeshWithBoxes(bundle, boxes, quiet_truth);
      auto sa = truth_nav.ok() ? (*truth_nav)->Snap(start, 1.0)
                               : absl::StatusOr<covplan::NavPoint>(truth_nav.status());
      auto sb = truth_nav.ok() ? (*truth_nav)->Snap(planned[plan.viewpoints(k).route_index()], 0.3)
                               : absl::StatusOr<covplan::NavPoint>(truth_nav.status());
      if (sa.ok() && sb.ok()) {
        auto path = (*truth_nav)->StraightPath(*sa, *sb);
        if (path.ok()) {
          std::printf("    the truth's path:");
          for (const auto& q : *path) std::printf(" (%.2f %.2f %.2f)", q.x(), q.y(), q.z());
          std::printf("\n");
        }
        if (path.ok()) {
          for (size_t i = 0; i + 1 < path->size(); ++i) {
            const Eigen::Vector3f d = (*path)[i + 1] - (*path)[i];
            for (float f = 0; f < 1; f += 0.02f) {
              const Eigen::Vector3f q = (*path)[i] + f * d;
              auto on = dyn.Snap(q, 0.3);
              if (!on.ok() || (on->position - q).head<2>().norm() > 0.08f) {
                std::printf(
                    "    the plan's path leaves the execution navmesh at (%.2f %.2f %.2f)\n", q.x(),
                    q.y(), q.z());
                i = path->size();
                break;
              }
            }
          }
        }
      }
    }
    if (rec_reach < reach || !done) {
      ++t.failed;
      std::printf("  %s scenario %d: recorded %d of %d reachable stops%s (boxes:", name.c_str(), s,
                  rec_reach, reach, done ? "" : ", not DONE");
      for (const auto& b : boxes) {
        std::printf(" [%.2f %.2f %.2f .. %.2f %.2f %.2f]", b.lo.x(), b.lo.y(), b.lo.z(), b.hi.x(),
                    b.hi.y(), b.hi.z());
      }
      std::printf(")\n");
    }
  }
  return t;
}

// Heap bytes in use (glibc's count of what malloc handed out and was not freed).
size_t HeapInUse() {
  const struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}

// The memory a robot session's monitor takes once obstacles came (its own tile cache and
// navmesh over the shared layers): `count` monitors, each told of one box on the route.
void PrintSessionMemory(const covplan::ModelBundle& bundle, const covplan::v1::Plan& plan,
                        const covplan::PlanVisibility& vis, int count = 16) {
  std::vector<Eigen::Vector3f> route;
  for (const auto& p : plan.route()) route.push_back(covplan::ToVector3f(p));
  const Eigen::Vector3f at = route[route.size() / 2];
  const auto points = covplan::BoxSides(
      {at - Eigen::Vector3f(0.2f, 0.2f, 0), at + Eigen::Vector3f(0.2f, 0.2f, 0.5f)});
  covplan::MonitorOptions mo;
  mo.footprint_width_m = bundle.manifest.params().robot().footprint_width_m();
  const size_t before = HeapInUse();
  std::vector<std::unique_ptr<covplan::RouteMonitor>> sessions;
  for (int i = 0; i < count; ++i) {
    sessions.push_back(
        std::make_unique<covplan::RouteMonitor>(bundle.nav_layers, plan, mo, vis.Relocation()));
    sessions.back()->ObserveObstacles(points, 1.0);
  }
  const size_t with = HeapInUse();
  std::printf("  a session's monitor with obstacles: %.2f MB (the shared layers: %.2f MB)\n",
              (with - before) / 1e6 / count, bundle.nav_layers->Serialize().size() / 1e6);
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string cache = (fs::temp_directory_path() / "covplan_obstacle_scenarios").string();
  int total_scenarios = 200;
  uint64_t seed = 1;
  std::string only;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cache-dir") cache = argv[++i];
    if (a == "--scenarios") total_scenarios = std::atoi(argv[++i]);
    if (a == "--seed") seed = std::strtoull(argv[++i], nullptr, 10);
    if (a == "--only") only = argv[++i];
  }
  const char* shared_env = std::getenv("COVPLAN_SHARED_MODELS");
  const std::string shared =
      shared_env != nullptr && *shared_env != '\0' ? shared_env : COVPLAN_SHARED_MODELS_DIR;
  struct Building {
    const char* name;
    std::string path;
    std::optional<Eigen::Vector3f> start;
    double share;  // of the scenarios (the fresh navmesh of a large building takes seconds)
  };
  const Building buildings[] = {
      {"artificial", std::string(COVPLAN_SOURCE_DATA_DIR) + "/artificial_building.obj",
       Eigen::Vector3f(1.5f, 1.5f, 0), 0.4},
      {"duplex", shared + "/duplex_apartment/duplex_apartment_nodoors.ply", std::nullopt, 0.25},
      {"small_house", shared + "/aws_small_house/aws_small_house_visual.ply", std::nullopt, 0.2},
      {"willow_office", shared + "/willowgarage_office/willowgarage_visual.ply", std::nullopt,
       0.15},
  };
  Totals all;
  for (const auto& b : buildings) {
    if (!only.empty() && only != b.name) continue;
    if (!fs::exists(b.path)) {
      std::printf("%-14s skipped: %s is not there\n", b.name, b.path.c_str());
      continue;
    }
    covplan::v1::ConversionParams params;
    *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
    covplan::Context ctx;
    auto cached = covplan::LoadOrConvert(b.path, params, cache, ctx);
    if (!cached.ok()) {
      std::fprintf(stderr, "%s: %s\n", b.name, std::string(cached.status().message()).c_str());
      return 1;
    }
    covplan::PlanRequest request;
    request.viewpoints.sensor = *covplan::LoadSensorProfile("vlp16");
    request.viewpoints.start = b.start;
    auto plan = covplan::BuildPlan(cached->bundle, request, ctx);
    if (!plan.ok()) {
      std::fprintf(stderr, "%s: %s\n", b.name, std::string(plan.status().message()).c_str());
      return 1;
    }
    auto vis = covplan::PlanVisibility::Compute(cached->bundle, plan->plan, ctx);
    if (!vis.ok()) return 1;
    const int n = std::max(1, static_cast<int>(std::lround(b.share * total_scenarios)));
    std::printf("%s: %d stops, %.1f m route; %d scenarios\n", b.name, plan->plan.viewpoints_size(),
                plan->plan.metrics().path_length_m(), n);
    std::fflush(stdout);
    const Totals t = RunBuilding(b.name, cached->bundle, plan->plan, **vis, n, seed);
    t.Print(b.name);
    PrintSessionMemory(cached->bundle, plan->plan, **vis);
    std::fflush(stdout);
    all.Add(t);
  }
  all.Print("all");
  return all.failed == 0 ? 0 : 1;
}
