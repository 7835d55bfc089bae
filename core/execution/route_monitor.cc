#include "core/execution/route_monitor.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/route/tsp.h"
#include "core/util/vec3_proto.h"

namespace covplan {
namespace {

float Flat(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::hypot(a.x() - b.x(), a.y() - b.y());
}

// The robot's centre may come this close to an obstacle point's cut (Detour's paths run along
// the cut's edge, which the cell grid puts up to a cell inside the radius).
constexpr float kClearanceToleranceM = 0.06f;
constexpr int kMaxObstacles = 4096;

}  // namespace

RouteMonitor::RouteMonitor(std::shared_ptr<const NavLayers> layers, const v1::Plan& plan,
                           MonitorOptions o, StopRelocation relocation)
    : layers_(std::move(layers)),
      o_(o),
      relocation_(std::move(relocation)),
      obstacles_(o.obstacle_cell_m) {
  for (const auto& p : plan.route()) route_.push_back(ToVector3f(p));
  for (const auto& v : plan.viewpoints()) {
    waypoint_index_.push_back(v.route_index());
    planned_base_.push_back(v.route_index() < route_.size() ? route_[v.route_index()]
                                                            : ToVector3f(v.base_position()));
  }
  skipped_.assign(waypoint_index_.size(), 0);
  moved_.assign(waypoint_index_.size(), 0);
  order_.resize(waypoint_index_.size());
  for (size_t k = 0; k < order_.size(); ++k) order_[k] = static_cast<int>(k);
  if (!route_.empty()) robot_ = route_[0];
}

double RouteMonitor::distance_left_m() const {
  if (route_.empty()) return 0;
  double d = (route_[std::min(progress_ + 1, route_.size() - 1)] - robot_).norm();
  for (size_t i = progress_ + 1; i + 1 < route_.size(); ++i)
    d += (route_[i + 1] - route_[i]).norm();
  return d;
}

std::vector<MonitorEvent> RouteMonitor::UpdatePose(const Eigen::Vector3f& position) {
  RobotReport r;
  r.position = position;
  return Apply(r);
}

std::vector<MonitorEvent> RouteMonitor::ObserveObstacles(const std::vector<Eigen::Vector3f>& points,
                                                         double time_s) {
  RobotReport r;
  r.obstacle_points = points;
  r.time_s = time_s;
  return Apply(r);
}

std::vector<MonitorEvent> RouteMonitor::ReportStuck() {
  RobotReport r;
  r.stuck = true;
  return Apply(r);
}

std::vector<MonitorEvent> RouteMonitor::Apply(const RobotReport& report) {
  ++serial_;
  std::vector<MonitorEvent> events;
  if (route_.empty()) return events;
  if (report.position && report.position->allFinite()) {
    robot_ = *report.position;
    Progress(robot_, events);
  }
  Box changed;
  absl::Status st = AddObstacles(report.obstacle_points, report.time_s, changed);
  if (report.stuck) {
    Box bar;
    if (auto s = AddObstacles(StuckBar(), report.time_s, bar); st.ok()) st = s;
    changed.lo = changed.lo.cwiseMin(bar.lo);
    changed.hi = changed.hi.cwiseMax(bar.hi);
  }
  if (auto s = Forget(report); st.ok()) st = s;
  if (nav_ && !changed.empty()) {
    std::string why;
    if (Replan(changed, events, why)) {
      events.push_back({MonitorEvent::kReplanned, next_waypoint(), why});
    }
  }
  if (!st.ok()) {
    events.push_back({MonitorEvent::kReplanned, next_waypoint(),
                      "obstacles not all taken into account: " + std::string(st.message())});
  }
  const int n = waypoint_count();
  while (pos_ < n && skipped_[order_[pos_]]) ++pos_;
  if (pos_ >= n && !done_) {
    done_ = true;
    events.push_back({MonitorEvent::kDone, -1, "every waypoint handled"});
  }
  return events;
}

void RouteMonitor::Progress(const Eigen::Vector3f& position, std::vector<MonitorEvent>& events) {
  const int n = waypoint_count();
  while (pos_ < n && skipped_[order_[pos_]]) ++pos_;
  // Progress: the route point nearest to the robot, never going back nor past the next stop.
  size_t best = progress_;
  float best_d = Flat(route_[progress_], position);
  const size_t horizon = std::min(route_.size(), progress_ + 64);
  const size_t limit = pos_ < n ? waypoint_index_[order_[pos_]] : route_.size();
  for (size_t i = progress_; i < horizon && i <= limit; ++i) {
    const float d = Flat(route_[i], position);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  progress_ = best;
  while (pos_ < n) {
    const int k = order_[pos_];
    if (skipped_[k]) {
      ++pos_;
      continue;
    }
    const Eigen::Vector3f& target = route_[waypoint_index_[k]];
    if (Flat(target, position) > o_.reach_tolerance_m ||
        std::abs(target.z() - position.z()) > 0.5f) {
      break;
    }
    events.push_back({MonitorEvent::kRecord, k, "at viewpoint"});
    progress_ = std::max(progress_, waypoint_index_[k]);
    ++pos_;
  }
}

absl::Status RouteMonitor::EnsureNavMesh() {
  if (nav_) return absl::OkStatus();
  if (!layers_) return absl::FailedPreconditionError("no execution navmesh for this plan");
  auto nav = ObstacleNavMesh::Create(layers_, kMaxObstacles);
  if (!nav.ok()) return nav.status();
  nav_ = *std::move(nav);
  return absl::OkStatus();
}

absl::Status RouteMonitor::AddObstacles(const std::vector<Eigen::Vector3f>& points, double time_s,
                                        Box& changed) {
  bool any = false;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    any |= obstacles_.Add(p, time_s, serial_).second;
  }
  return any ? Cut(changed) : absl::OkStatus();
}

absl::Status RouteMonitor::Cut(Box& changed) {
  if (auto st = EnsureNavMesh(); !st.ok()) return st;
  const NavMesh& nav = nav_->navmesh();
  const float r = radius(), h = height();
  const float step = static_cast<float>(layers_->agent().max_step_m);
  absl::Status st;
  obstacles_.ForEach([&](ObstaclePoint& o) {
    if (o.judged || !st.ok()) return;
    o.judged = true;
    const Eigen::Vector3f& p = o.point;
    // The floor under the point: an obstacle only if the robot can neither step over it nor
    // pass under it. A point over no floor (in a wall, outside) is kept but cuts nothing.
    auto floor = nav.Snap(p - Eigen::Vector3f(0, 0, 0.5f * h), 0.5f * h + r + 0.2f);
    const float above = floor.ok() ? p.z() - floor->position.z() : -1;
    o.blocks = floor.ok() && Flat(floor->position, p) <= r + 0.6f && above > step && above <= h;
    if (!o.blocks) return;
    changed.lo = changed.lo.cwiseMin(Eigen::Vector3f(p.x() - r, p.y() - r, p.z() - h));
    changed.hi = changed.hi.cwiseMax(Eigen::Vector3f(p.x() + r, p.y() + r, p.z()));
    // A point of a column cut already within half the robot's height blocks nearly the same
    // floors: no second cylinder (a lidar sees an object's side every 0.1 m up).
    if (obstacles_.CutNear(p, 0.5f * h) != nullptr) return;
    auto cut = nav_->AddCylinder(p, r, p.z() - h, p.z());
    if (cut.ok()) {
      o.cut = *cut;
    } else if (cut.status().code() != absl::StatusCode::kResourceExhausted) {
      st = cut.status();
    }  // past the limit: the point still blocks the route check, uncut until one expires
  });
  if (auto u = nav_->Update(); st.ok()) st = u;
  return st;
}

absl::Status RouteMonitor::Forget(const RobotReport& report) {
  const bool expire = o_.obstacle_ttl_s > 0 && report.time_s > 0;
  const bool observed = report.observed_radius_m > 0 && report.position.has_value();
  if (!expire && !observed) return absl::OkStatus();
  absl::Status st;
  bool any = false;
  obstacles_.RemoveIf(
      [&](const ObstaclePoint& o) {
        const bool drop =
            (expire && o.seen_s > 0 && o.seen_s < report.time_s - o_.obstacle_ttl_s) ||
            (observed && o.seen_in != serial_ &&
             Flat(o.point, *report.position) < report.observed_radius_m &&
             std::abs(o.point.z() - report.position->z()) < 2.0f);
        if (!drop || o.cut == 0 || !nav_) return drop;
        // Kept when its cut cannot be taken back, so the map and the navmesh stay alike.
        const absl::Status removed = nav_->Remove(o.cut);
        if (!removed.ok()) {
          if (st.ok()) st = removed;
          return false;
        }
        any = true;
        return true;
      },
      [](const ObstaclePoint&) {});
  if (any) {
    if (auto u = nav_->Update(); st.ok()) st = u;
  }
  return st;
}

std::vector<Eigen::Vector3f> RouteMonitor::StuckBar() const {
  // The point stuck_ahead_m along the route from the robot, and the route's direction there.
  Eigen::Vector3f at = robot_, dir = Eigen::Vector3f::UnitX();
  float left = o_.stuck_ahead_m;
  Eigen::Vector3f p = robot_;
  // Ahead is the route after the point the robot passed, or the next stop itself when the
  // robot's progress is at it already (it is on its way there, not within reach yet).
  const bool at_stop = pos_ < waypoint_count() && waypoint_index_[order_[pos_]] == progress_;
  for (size_t i = at_stop ? progress_ : progress_ + 1; i < route_.size(); ++i) {
    Eigen::Vector3f d = route_[i] - p;
    d.z() = 0;
    const float len = d.norm();
    if (len < 1e-4f) continue;
    dir = d / len;
    if (len >= left) {
      at = p + dir * left;
      left = 0;
      break;
    }
    left -= len;
    p = route_[i];
    at = p;
  }
  const Eigen::Vector3f across(-dir.y(), dir.x(), 0);
  std::vector<Eigen::Vector3f> bar;
  const float half = 0.5f * o_.footprint_width_m;
  for (float t = -half; t <= half + 1e-4f; t += 0.5f * o_.obstacle_cell_m) {
    bar.push_back(at + t * across + Eigen::Vector3f(0, 0, 0.5f * height()));
  }
  return bar;
}

bool RouteMonitor::Blocked(const Eigen::Vector3f& floor_point) const {
  return obstacles_.Blocks(floor_point, radius() - kClearanceToleranceM, height());
}

bool RouteMonitor::LegBlocked(size_t from, size_t to, const Box& changed) const {
  const bool current = from == progress_;
  std::vector<Eigen::Vector3f> leg;
  if (current) leg.push_back(robot_);
  for (size_t i = current ? from + 1 : from; i <= to && i < route_.size(); ++i) {
    leg.push_back(route_[i]);
  }
  if (current && from == to && to < route_.size()) leg.push_back(route_[to]);  // at the stop
  if (leg.empty()) return false;
  Eigen::Vector3f lo = leg[0], hi = leg[0];
  for (const auto& p : leg) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (hi.x() < changed.lo.x() || lo.x() > changed.hi.x() || hi.y() < changed.lo.y() ||
      lo.y() > changed.hi.y() || hi.z() < changed.lo.z() - 0.5f || lo.z() > changed.hi.z() + 0.5f) {
    return false;
  }
  if (Blocked(leg[0])) return true;
  for (size_t i = 0; i + 1 < leg.size(); ++i) {
    if (SegmentBlocked(leg[i], leg[i + 1])) return true;
  }
  return false;
}

bool RouteMonitor::SegmentBlocked(const Eigen::Vector3f& a, const Eigen::Vector3f& b) const {
  const Eigen::Vector3f d = b - a;
  const int steps = std::max(1, static_cast<int>(std::ceil(d.norm() / 0.05f)));
  for (int s = 1; s <= steps; ++s) {
    if (Blocked(a + d * (static_cast<float>(s) / steps))) return true;
  }
  return false;
}

std::vector<NavPoint> RouteMonitor::FreeNear(const Eigen::Vector3f& base, float min_m, float max_m,
                                             float step_m) const {
  const NavMesh& nav = nav_->navmesh();
  std::vector<NavPoint> out;
  for (float r = min_m; r <= max_m + 1e-3f; r += step_m) {
    const int count = r <= 0 ? 1 : std::max(8, static_cast<int>(std::round(2 * M_PI * r / step_m)));
    for (int i = 0; i < count; ++i) {
      const double a = 2 * M_PI * i / count;
      const Eigen::Vector3f q = base + Eigen::Vector3f(static_cast<float>(r * std::cos(a)),
                                                       static_cast<float>(r * std::sin(a)), 0);
      auto s = nav.Snap(q, 0.3);
      if (!s.ok() || Flat(s->position, q) > 0.1f || std::abs(s->position.z() - base.z()) > 0.3f ||
          Blocked(s->position)) {
        continue;
      }
      out.push_back(*s);
    }
  }
  return out;
}

void RouteMonitor::Splice(size_t from, size_t to, const std::vector<Eigen::Vector3f>& path) {
  std::vector<Eigen::Vector3f> route(route_.begin(), route_.begin() + from);
  route.insert(route.end(), path.begin(), path.end());
  const size_t end = route.size() - 1;
  route.insert(route.end(), route_.begin() + to + 1, route_.end());
  const long shift = static_cast<long>(end) - static_cast<long>(to);
  for (size_t& index : waypoint_index_) {
    if (index > to) {
      index += shift;
    } else if (index == to) {
      index = end;
    } else if (index > from) {
      index = from;  // a stop skipped on this leg: never driven to
    }
  }
  route_ = std::move(route);
}

bool RouteMonitor::Replan(const Box& changed, std::vector<MonitorEvent>& events, std::string& why) {
  const NavMesh& nav = nav_->navmesh();
  bool route_changed = false, skipped_any = false, force = false;
  int detours = 0;
  int prev = -1;  // the stop before the leg; -1: the robot
  double replanned_m = 0;
  auto skip = [&](int k, std::string reason) {
    skipped_[k] = 1;
    skipped_any = true;
    force = true;  // the next leg starts where this one did
    events.push_back({MonitorEvent::kSkipped, k, std::move(reason)});
  };
  for (int j = pos_; j < waypoint_count(); ++j) {
    const int k = order_[j];
    if (skipped_[k]) continue;
    const size_t from = prev < 0 ? progress_ : waypoint_index_[prev];
    const size_t to = waypoint_index_[k];
    if (!force && !LegBlocked(from, to, changed)) {
      prev = k;
      continue;
    }
    const Eigen::Vector3f start = prev < 0 ? robot_ : route_[from];
    const Eigen::Vector3f base = planned_base_[k];
    const Eigen::Vector3f goal_before = route_[to];  // the base, or where a replan moved it
    // Where the leg can start: the robot's place or the stop before. Either may lie on a sliver
    // of floor that obstacles (or the tile cache's layers, at a threshold) keep apart from the
    // rest, so also the route points ahead of the robot as far as they are free, and those
    // behind the start (the way it came): it drives along the route to the first from which a
    // way goes on. Each with the route points driven to reach it and the part it reaches.
    std::vector<std::pair<Eigen::Vector3f, std::vector<Eigen::Vector3f>>> starts{{start, {}}};
    if (prev < 0) {
      std::vector<Eigen::Vector3f> along;
      Eigen::Vector3f last = start;
      for (size_t i = progress_ + 1; i < to && starts.size() < 12; ++i) {
        if (SegmentBlocked(last, route_[i])) break;
        along.push_back(route_[i]);
        starts.emplace_back(route_[i], along);
        last = route_[i];
      }
    }
    // Back along the way the robot came to the start (the route before it).
    std::vector<Eigen::Vector3f> back;
    for (size_t i = prev < 0 ? progress_ + 1 : from; i-- > 0 && back.size() < 12;) {
      if (Blocked(route_[i])) break;
      back.push_back(route_[i]);
      starts.emplace_back(route_[i], back);
    }
    struct Part {
      NavPoint from;
      std::vector<Eigen::Vector3f> along;  // driven before `from`
      std::vector<uint64_t> polygons;
    };
    std::vector<Part> parts;
    for (size_t i = 0; i < starts.size(); ++i) {
      auto a = nav.Snap(starts[i].first, i == 0 ? 1.0 : 0.3);
      if (!a.ok()) continue;
      bool known = false;
      for (const auto& p : parts) {
        known |= std::binary_search(p.polygons.begin(), p.polygons.end(), a->polygon);
      }
      if (!known) parts.push_back({*a, starts[i].second, nav.ReachableFrom(a->polygon)});
    }
    auto part_of = [&](const NavPoint& q) -> int {
      for (size_t i = 0; i < parts.size(); ++i) {
        if (std::binary_search(parts[i].polygons.begin(), parts[i].polygons.end(), q.polygon)) {
          return static_cast<int>(i);
        }
      }
      return -1;
    };
    // The goal: the base; else free floor within the reach tolerance (the robot there is at
    // the stop); else the nearest free pose within relocate_radius_m that a path reaches and
    // the relocation rule accepts.
    std::optional<NavPoint> goal;
    int from_part = -1;
    const bool base_blocked = Blocked(base);
    if (!base_blocked) {
      auto on = nav.Snap(base, 0.3);
      if (on.ok() && Flat(on->position, base) <= 0.1f && (from_part = part_of(*on)) >= 0) {
        goal = *on;
      }
    }
    if (!goal) {
      // The nearest free floor (obstacles are holes in the navmesh), then rings around the
      // base: a part the nearest point is not in may still have floor within reach.
      std::vector<NavPoint> near;
      if (auto on = nav.Snap(base, o_.reach_tolerance_m);
          on.ok() && std::abs(on->position.z() - base.z()) <= 0.3f && !Blocked(on->position)) {
        near.push_back(*on);
      }
      for (const NavPoint& q : FreeNear(base, 0.1f, o_.reach_tolerance_m, 0.1f)) near.push_back(q);
      for (const NavPoint& q : near) {
        if ((q.position - base).head<2>().norm() <= o_.reach_tolerance_m &&
            (from_part = part_of(q)) >= 0) {
          goal = q;
          break;
        }
      }
    }
    if (!goal) {
      std::vector<NavPoint> reachable;
      for (const NavPoint& q :
           FreeNear(base, o_.relocate_step_m, o_.relocate_radius_m, o_.relocate_step_m)) {
        if (part_of(q) >= 0) reachable.push_back(q);
      }
      std::vector<Eigen::Vector3f> bases;
      for (const auto& q : reachable) bases.push_back(q.position);
      const int pick = bases.empty() ? -1 : relocation_ ? relocation_(k, bases) : 0;
      if (pick >= 0 && pick < static_cast<int>(reachable.size())) {
        goal = reachable[pick];
        from_part = part_of(*goal);
      }
    }
    if (!goal) {
      skip(k, absl::StrFormat("unreachable: %s, and no free pose within %.1f m that a way "
                              "reaches sees its targets",
                              base_blocked ? "an obstacle stands on its base pose"
                                           : "no way around the obstacles reaches it (searched "
                                             "with every obstacle at its size)",
                              o_.relocate_radius_m));
      continue;
    }
    auto path = nav.StraightPath(parts[from_part].from, *goal);
    if (!path.ok() || path->empty()) {
      skip(k,
           "unreachable: no way around the obstacles reaches it (searched with every obstacle "
           "at its size)");
      continue;
    }
    const float moved_m = Flat(goal->position, base);
    const bool at_base = moved_m <= 0.05f;
    if (Flat(goal->position, goal_before) > 0.05f && (!at_base || moved_[k])) {
      std::string why;
      if (at_base) {
        why = "its base pose is free again";
      } else if (base_blocked) {
        why = "an obstacle stands on its base pose";
      } else if (moved_m <= o_.reach_tolerance_m) {
        why = "its base pose is cut off, floor beside it is not";
      } else {
        why = "no way reaches its base pose; this pose sees its targets";
      }
      events.push_back({MonitorEvent::kMoved, k,
                        absl::StrFormat("%s: moved %.2f m from it to (%.2f, %.2f)", why, moved_m,
                                        goal->position.x(), goal->position.y()),
                        goal->position});
    }
    moved_[k] = at_base ? 0 : 1;
    if (!parts[from_part].along.empty()) {
      // From the leg's start along the route to where the new way starts.
      const auto& along = parts[from_part].along;
      path->insert(path->begin(), along.begin(), along.end() - 1);
      path->insert(path->begin(), start);
    }
    if (prev >= 0) path->front() = route_[from];  // the stop before stays where it is
    for (size_t i = 1; i < path->size(); ++i) replanned_m += ((*path)[i] - (*path)[i - 1]).norm();
    Splice(from, to, *path);
    route_changed = true;
    force = false;
    ++detours;
    prev = k;
  }
  if (detours > 0) {
    why = absl::StrFormat("obstacles near (%.2f, %.2f): %d leg%s replanned, %.1f m",
                          0.5f * (changed.lo.x() + changed.hi.x()),
                          0.5f * (changed.lo.y() + changed.hi.y()), detours,
                          detours == 1 ? "" : "s", replanned_m);
  }
  if (skipped_any) {
    std::string reorder;
    if (Reorder(reorder)) {
      route_changed = true;
      why = why.empty() ? reorder : why + "; " + reorder;
    } else if (why.empty()) {
      why = "a stop was skipped; the route goes on to the next";
      route_changed = true;
    }
  }
  return route_changed;
}

bool RouteMonitor::Reorder(std::string& why) {
  const NavMesh& nav = nav_->navmesh();
  std::vector<int> rest;  // the waypoints left, in the current order
  std::vector<int> handled(order_.begin(), order_.begin() + pos_);
  for (int j = pos_; j < waypoint_count(); ++j) {
    (skipped_[order_[j]] ? handled : rest).push_back(order_[j]);
  }
  const size_t m = rest.size();
  if (m < 2 || static_cast<int>(m) > o_.max_reorder_waypoints) return false;
  // Node 0 is the robot; node i is rest[i - 1]. Costs are the lengths of Detour's paths
  // around the known obstacles (the route stage's costs, on the execution navmesh).
  std::vector<NavPoint> nodes;
  auto robot = nav.Snap(robot_, 1.0);
  if (!robot.ok()) return false;
  nodes.push_back(*robot);
  for (int k : rest) {
    auto p = nav.Snap(route_[waypoint_index_[k]], 0.3);
    if (!p.ok()) return false;
    nodes.push_back(*p);
  }
  std::vector<std::vector<std::vector<Eigen::Vector3f>>> paths(
      m + 1, std::vector<std::vector<Eigen::Vector3f>>(m + 1));
  CostMatrix costs(m + 1);
  for (size_t i = 0; i <= m; ++i) {
    for (size_t j = i + 1; j <= m; ++j) {
      auto path = nav.StraightPath(nodes[i], nodes[j]);
      double len = kInfinity;
      if (path.ok()) {
        len = 0;
        for (size_t q = 1; q < path->size(); ++q) len += ((*path)[q] - (*path)[q - 1]).norm();
        paths[i][j] = *path;
        paths[j][i].assign(path->rbegin(), path->rend());
      }
      costs.at(i, j) = costs.at(j, i) = len;
    }
  }
  std::vector<uint32_t> current(m + 1);
  for (size_t i = 0; i <= m; ++i) current[i] = static_cast<uint32_t>(i);
  const double current_m = PathCost(costs, current, false);
  TspOptions t;
  t.solver = m <= static_cast<size_t>(kMaxExactTspWaypoints) ? TspSolver::kExact : TspSolver::kIls;
  auto best = SolveTsp(costs, t);
  if (!best.ok() || !std::isfinite(best->cost) ||
      !(best->cost < current_m - o_.min_reorder_gain_m)) {
    return false;
  }
  // The route so far, then the legs in the new order; the skipped waypoints count as handled.
  std::vector<Eigen::Vector3f> route(route_.begin(), route_.begin() + progress_ + 1);
  route.back() = nodes[0].position;
  order_ = handled;
  pos_ = static_cast<int>(handled.size());
  for (size_t i = 1; i <= m; ++i) {
    const auto& leg = paths[best->order[i - 1]][best->order[i]];
    route.insert(route.end(), leg.begin() + 1, leg.end());
    if (leg.size() < 2) route.push_back(nodes[best->order[i]].position);
    const int k = rest[best->order[i] - 1];
    waypoint_index_[k] = route.size() - 1;
    order_.push_back(k);
  }
  for (int k : handled) waypoint_index_[k] = std::min(waypoint_index_[k], progress_);
  route_ = std::move(route);
  why = absl::StrFormat("re-ordered the %d waypoints left after a skip: %.1f m instead of %.1f m",
                        m, best->cost, current_m);
  return true;
}

v1::MonitorState RouteMonitor::State() const {
  v1::MonitorState st;
  for (const auto& p : route_) SetVec(st.add_route(), p);
  for (size_t i : waypoint_index_) st.add_waypoint_route_index(i);
  for (char k : skipped_) st.add_skipped(k != 0);
  for (char k : moved_) st.add_moved(k != 0);
  st.set_handled(pos_);
  for (int k : order_) st.add_order(k);
  st.set_progress_index(progress_);
  st.set_done(done_);
  SetVec(st.mutable_robot(), robot_);
  const_cast<ObstacleMap&>(obstacles_).ForEach([&](ObstaclePoint& o) {
    SetVec(st.add_obstacles(), o.point);
    st.add_obstacle_seen_s(o.seen_s);
  });
  return st;
}

absl::Status RouteMonitor::Restore(const v1::MonitorState& st) {
  const int n = waypoint_count();
  if (st.route_size() == 0 || st.waypoint_route_index_size() != n || st.skipped_size() != n ||
      st.order_size() != n || st.handled() < 0 || st.handled() > n ||
      st.progress_index() >= static_cast<uint64_t>(st.route_size()) ||
      (st.moved_size() != 0 && st.moved_size() != n)) {
    return absl::InvalidArgumentError("the saved execution state does not fit this plan");
  }
  std::vector<char> seen(n, 0);
  for (int k : st.order()) {
    if (k < 0 || k >= n || seen[k]++) {
      return absl::InvalidArgumentError("the saved execution state has a broken waypoint order");
    }
  }
  for (int k = 0; k < n; ++k) {
    // A skipped stop is never driven to (states saved by older servers may hold one past the
    // route's end); any other must be on the route.
    if (!st.skipped(k) && st.waypoint_route_index(k) >= static_cast<uint64_t>(st.route_size())) {
      return absl::InvalidArgumentError("the saved execution state has a waypoint off its route");
    }
  }
  route_.clear();
  for (const auto& p : st.route()) route_.push_back(ToVector3f(p));
  for (int k = 0; k < n; ++k) {
    waypoint_index_[k] = std::min<uint64_t>(st.waypoint_route_index(k), route_.size() - 1);
    skipped_[k] = st.skipped(k) ? 1 : 0;
    moved_[k] = st.moved_size() == n && st.moved(k) ? 1 : 0;
    order_[k] = st.order(k);
  }
  pos_ = st.handled();
  progress_ = st.progress_index();
  done_ = st.done();
  robot_ = ToVector3f(st.robot());
  nav_.reset();
  obstacles_ = ObstacleMap(o_.obstacle_cell_m);
  for (int i = 0; i < st.obstacles_size(); ++i) {
    obstacles_.Add(ToVector3f(st.obstacles(i)),
                   i < st.obstacle_seen_s_size() ? st.obstacle_seen_s(i) : 0.0);
  }
  return absl::OkStatus();
}

}  // namespace covplan
