#include "core/execution/route_monitor.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/plan/plan_export.h"
#include "core/route/tsp.h"

namespace covplan {
namespace {

Eigen::Vector3f V(const v1::Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

float Flat(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::hypot(a.x() - b.x(), a.y() - b.y());
}

}  // namespace

RouteMonitor::RouteMonitor(const NavMesh& navmesh, const v1::Plan& plan, MonitorOptions o)
    : navmesh_(navmesh), o_(o) {
  for (const auto& p : plan.route()) route_.push_back(V(p));
  for (const auto& v : plan.viewpoints()) waypoint_index_.push_back(v.route_index());
  skipped_.assign(waypoint_index_.size(), 0);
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
  std::vector<MonitorEvent> events;
  robot_ = position;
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
  // DONE once the last stop is handled, whether it was reached now or skipped while the robot
  // was on its way (then this pose, which reached nothing, ends the mission).
  if (pos_ >= n && !done_) {
    done_ = true;
    events.push_back({MonitorEvent::kDone, -1, "every waypoint handled"});
  }
  return events;
}

bool RouteMonitor::PoseBlocked(const Eigen::Vector3f& p, const Eigen::Vector3f& heading) const {
  const float yaw = std::atan2(heading.y(), heading.x());
  return obstacles_.Blocks(p, yaw, o_.footprint_length_m, o_.footprint_width_m, o_.robot_height_m);
}

bool RouteMonitor::FindBlocked(size_t from, size_t* first, size_t* last) const {
  bool found = false;
  for (size_t i = from; i + 1 < route_.size(); ++i) {
    const Eigen::Vector3f d = route_[i + 1] - route_[i];
    const float len = d.norm();
    const int steps = std::max(1, static_cast<int>(len / o_.check_step_m));
    bool blocked = false;
    for (int s = 0; s <= steps && !blocked; ++s) {
      blocked = PoseBlocked(route_[i] + d * (static_cast<float>(s) / steps), d);
    }
    if (blocked && !found) {
      found = true;
      *first = i;
    }
    if (found && !blocked) {
      *last = i;  // the first free route point after the stretch
      return true;
    }
  }
  if (found) *last = route_.size() - 1;
  return found;
}

std::vector<MonitorEvent> RouteMonitor::ObserveObstacles(
    const std::vector<Eigen::Vector3f>& points) {
  for (const auto& p : points) obstacles_.Add(p);
  return Replan();
}

std::vector<MonitorEvent> RouteMonitor::ReportStuck(float ahead_m) {
  // The point ahead_m along the route from the robot, and the route's direction there.
  Eigen::Vector3f at = robot_, dir = Eigen::Vector3f::UnitX();
  float left = ahead_m;
  Eigen::Vector3f p = robot_;
  for (size_t i = progress_ + 1; i < route_.size(); ++i) {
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
  for (float t = -half; t <= half + 1e-4f; t += 0.1f) {
    bar.push_back(at + t * across + Eigen::Vector3f(0, 0, 0.5f * o_.robot_height_m));
  }
  return ObserveObstacles(bar);
}

std::vector<MonitorEvent> RouteMonitor::Replan() {
  std::vector<MonitorEvent> events;
  // Avoid every polygon holding a known obstacle, not only this stretch's: a detour must not
  // run into an obstacle seen elsewhere. One closed copy of the navmesh serves every leg.
  const std::vector<uint64_t> closed = navmesh_.PolygonsNear(obstacles_.All(), 0.05f);
  std::unique_ptr<NavMesh> avoiding;
  auto snap = [&](const Eigen::Vector3f& p) { return navmesh_.Snap(p, 0.5); };
  bool skipped_any = false;
  size_t from = progress_;
  for (int guard = 0; guard < 32; ++guard) {
    size_t first = 0, last = 0;
    if (!FindBlocked(from, &first, &last)) break;
    if (!avoiding) {
      auto copy = navmesh_.WithClosedPolygons(closed);
      if (!copy.ok()) break;
      avoiding = std::move(*copy);
    }
    // The polygons a stretch starts or ends on stay open while it is replanned (the robot, or
    // a stop, stands on them), and are closed again after.
    std::vector<uint64_t> opened;
    auto open = [&](uint64_t ref) {
      if (std::find(closed.begin(), closed.end(), ref) == closed.end()) return;
      avoiding->SetPolygonOpen(ref, true);
      opened.push_back(ref);
    };
    // Anchors: the free point before the stretch, the waypoints inside it, the point after.
    std::vector<int> inside;
    for (int j = pos_; j < waypoint_count(); ++j) {
      const int k = order_[j];
      if (!skipped_[k] && waypoint_index_[k] > first && waypoint_index_[k] <= last)
        inside.push_back(k);
    }
    auto a = snap(first == progress_ ? robot_ : route_[first]);
    if (!a.ok()) break;
    open(a->polygon);
    std::vector<Eigen::Vector3f> spliced{a->position};
    std::vector<std::pair<int, size_t>> new_index;  // waypoint -> index into spliced
    NavPoint from_point = *a;
    auto leg = [&](const Eigen::Vector3f& to) -> bool {
      auto b = snap(to);
      if (!b.ok()) return false;
      open(b->polygon);
      auto path = avoiding->StraightPath(from_point, *b);
      if (!path.ok()) return false;
      for (size_t i = 1; i < path->size(); ++i) spliced.push_back((*path)[i]);
      if (path->size() < 2) spliced.push_back(b->position);
      from_point = *b;
      return true;
    };
    auto skip = [&](int k, const char* reason) {
      skipped_[k] = 1;
      skipped_any = true;
      events.push_back({MonitorEvent::kSkipped, k, reason});
    };
    for (int k : inside) {
      if (PoseBlocked(route_[waypoint_index_[k]], Eigen::Vector3f::UnitX()) ||
          !leg(route_[waypoint_index_[k]])) {
        skip(k, "unreachable: an obstacle blocks every way to this waypoint");
        continue;
      }
      new_index.emplace_back(k, spliced.size() - 1);
    }
    if (!leg(route_[last])) {
      // The far end cannot be reached: skip the waypoints after the stretch until one can be
      // reached again from the last anchor (or none is left, and the route ends there). The
      // waypoints inside the stretch were handled above.
      bool reached = false;
      for (int j = pos_; j < waypoint_count(); ++j) {
        const int k = order_[j];
        if (skipped_[k] || waypoint_index_[k] <= last) continue;
        if (leg(route_[waypoint_index_[k]])) {
          last = waypoint_index_[k];
          new_index.emplace_back(k, spliced.size() - 1);
          reached = true;
          break;
        }
        skip(k, "unreachable: the way there is blocked");
      }
      if (!reached) last = route_.size() - 1;  // the route ends at the last anchor reached
    }
    for (uint64_t ref : opened) avoiding->SetPolygonOpen(ref, false);
    // Splice: route_[0..first] + spliced[1..] + route_[last+1..].
    std::vector<Eigen::Vector3f> route(route_.begin(), route_.begin() + first + 1);
    if (first == progress_) route.back() = spliced.front();
    const size_t base = route.size();
    route.insert(route.end(), spliced.begin() + 1, spliced.end());
    const size_t tail = route.size();
    route.insert(route.end(), route_.begin() + last + 1, route_.end());
    const long shift = static_cast<long>(tail) - static_cast<long>(last + 1);
    for (int k = 0; k < waypoint_count(); ++k) {
      if (waypoint_index_[k] > last) waypoint_index_[k] += shift;
    }
    for (const auto& [k, i] : new_index) waypoint_index_[k] = base + i - 1;
    route_ = std::move(route);
    // Stops skipped inside a stretch cut off the route's end keep an index on the route.
    for (size_t& index : waypoint_index_) index = std::min(index, route_.size() - 1);
    double replanned_m = 0;
    for (size_t i = base; i < tail; ++i) replanned_m += (route_[i] - route_[i - 1]).norm();
    events.push_back({MonitorEvent::kReplanned, next_waypoint(),
                      absl::StrFormat("obstacle on the route near (%.2f, %.2f); %.1f m replanned",
                                      route_[first].x(), route_[first].y(), replanned_m)});
    from = first;  // check the new stretch too
  }
  if (skipped_any && avoiding) {
    for (auto& e : Reorder(*avoiding)) events.push_back(e);
  }
  return events;
}

std::vector<MonitorEvent> RouteMonitor::Reorder(NavMesh& avoiding) {
  std::vector<int> rest;  // the waypoints left, in the current order
  std::vector<int> handled(order_.begin(), order_.begin() + pos_);
  for (int j = pos_; j < waypoint_count(); ++j) {
    (skipped_[order_[j]] ? handled : rest).push_back(order_[j]);
  }
  const size_t m = rest.size();
  if (m < 2 || static_cast<int>(m) > o_.max_reorder_waypoints) return {};
  // Node 0 is the robot; node i is rest[i - 1]. Costs are the lengths of the Detour paths
  // around the known obstacles (the route stage's costs, on the closed navmesh).
  std::vector<NavPoint> nodes;
  auto robot = navmesh_.Snap(robot_, 0.5);
  if (!robot.ok()) return {};
  nodes.push_back(*robot);
  for (int k : rest) {
    auto p = navmesh_.Snap(route_[waypoint_index_[k]], 0.5);
    if (!p.ok()) return {};
    nodes.push_back(*p);
  }
  // The robot and the stops stand on their polygons: open (the copy is dropped after this).
  for (const auto& p : nodes) avoiding.SetPolygonOpen(p.polygon, true);
  std::vector<std::vector<std::vector<Eigen::Vector3f>>> paths(
      m + 1, std::vector<std::vector<Eigen::Vector3f>>(m + 1));
  CostMatrix costs(m + 1);
  for (size_t i = 0; i <= m; ++i) {
    for (size_t j = i + 1; j <= m; ++j) {
      auto path = avoiding.StraightPath(nodes[i], nodes[j]);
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
  t.solver = m + 1 <= 12 ? TspSolver::kExact : TspSolver::kIls;
  auto best = SolveTsp(costs, t);
  if (!best.ok() || !std::isfinite(best->cost) ||
      !(best->cost < current_m - o_.min_reorder_gain_m)) {
    return {};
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
  return {{MonitorEvent::kReplanned, next_waypoint(),
           absl::StrFormat("re-ordered the %zu waypoints left after a skip: %.1f m instead of "
                           "%.1f m",
                           m, best->cost, current_m)}};
}

v1::MonitorState RouteMonitor::State() const {
  v1::MonitorState st;
  for (const auto& p : route_) SetVec(st.add_route(), p);
  for (size_t i : waypoint_index_) st.add_waypoint_route_index(i);
  for (char k : skipped_) st.add_skipped(k != 0);
  st.set_handled(pos_);
  for (int k : order_) st.add_order(k);
  st.set_progress_index(progress_);
  st.set_done(done_);
  SetVec(st.mutable_robot(), robot_);
  for (const auto& p : obstacles_.All()) SetVec(st.add_obstacles(), p);
  return st;
}

absl::Status RouteMonitor::Restore(const v1::MonitorState& st) {
  const int n = waypoint_count();
  if (st.route_size() == 0 || st.waypoint_route_index_size() != n || st.skipped_size() != n ||
      st.order_size() != n || st.handled() < 0 || st.handled() > n ||
      st.progress_index() >= static_cast<uint64_t>(st.route_size())) {
    return absl::InvalidArgumentError("the saved execution state does not fit this plan");
  }
  std::vector<char> seen(n, 0);
  for (int k : st.order()) {
    if (k < 0 || k >= n || seen[k]++) {
      return absl::InvalidArgumentError("the saved execution state has a broken waypoint order");
    }
  }
  for (int k = 0; k < n; ++k) {
    // A skipped stop is never driven to (states saved before the fix above may hold one past
    // the route's end); any other must be on the route.
    if (!st.skipped(k) && st.waypoint_route_index(k) >= static_cast<uint64_t>(st.route_size())) {
      return absl::InvalidArgumentError("the saved execution state has a waypoint off its route");
    }
  }
  route_.clear();
  for (const auto& p : st.route()) route_.push_back(V(p));
  for (int k = 0; k < n; ++k) {
    waypoint_index_[k] = std::min<uint64_t>(st.waypoint_route_index(k), route_.size() - 1);
    skipped_[k] = st.skipped(k) ? 1 : 0;
    order_[k] = st.order(k);
  }
  pos_ = st.handled();
  progress_ = st.progress_index();
  done_ = st.done();
  robot_ = V(st.robot());
  obstacles_ = ObstacleMap();
  for (const auto& p : st.obstacles()) obstacles_.Add(V(p));
  return absl::OkStatus();
}

}  // namespace covplan
