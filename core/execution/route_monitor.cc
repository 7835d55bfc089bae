#include "core/execution/route_monitor.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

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
  // Progress: the route point nearest to the robot, never going back.
  size_t best = progress_;
  float best_d = Flat(route_[progress_], position);
  const size_t horizon = std::min(route_.size(), progress_ + 64);
  for (size_t i = progress_; i < horizon; ++i) {
    if (next_ < waypoint_count() && i > waypoint_index_[next_]) break;  // not past the next stop
    const float d = Flat(route_[i], position);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  progress_ = best;
  while (next_ < waypoint_count()) {
    if (skipped_[next_]) {
      ++next_;
      continue;
    }
    const Eigen::Vector3f& target = route_[waypoint_index_[next_]];
    if (Flat(target, position) > o_.reach_tolerance_m ||
        std::abs(target.z() - position.z()) > 0.5f) {
      break;
    }
    events.push_back({MonitorEvent::kRecord, next_, "at viewpoint"});
    progress_ = std::max(progress_, waypoint_index_[next_]);
    ++next_;
  }
  if (next_ >= waypoint_count() && !events.empty()) {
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

std::vector<MonitorEvent> RouteMonitor::Replan() {
  std::vector<MonitorEvent> events;
  size_t from = progress_;
  for (int guard = 0; guard < 32; ++guard) {
    size_t first = 0, last = 0;
    if (!FindBlocked(from, &first, &last)) break;
    // Anchors: the free point before the stretch, the waypoints inside it, the point after.
    std::vector<size_t> inside;
    for (int k = next_; k < waypoint_count(); ++k) {
      if (!skipped_[k] && waypoint_index_[k] > first && waypoint_index_[k] <= last)
        inside.push_back(k);
    }
    // Avoid every polygon holding a known obstacle, not only this stretch's: a detour must not
    // run into an obstacle seen elsewhere.
    std::vector<uint64_t> excluded = navmesh_.PolygonsNear(obstacles_.All(), 0.05f);
    auto snap = [&](const Eigen::Vector3f& p) { return navmesh_.Snap(p, 0.5); };
    auto a = snap(first == progress_ ? robot_ : route_[first]);
    if (!a.ok()) break;
    // Never exclude the polygons the stretch starts or ends on.
    auto keep = [&](uint64_t ref) {
      excluded.erase(std::remove(excluded.begin(), excluded.end(), ref), excluded.end());
    };
    keep(a->polygon);
    std::vector<Eigen::Vector3f> spliced{a->position};
    std::vector<std::pair<int, size_t>> new_index;  // waypoint -> index into spliced
    bool ok = true;
    NavPoint from_point = *a;
    auto leg = [&](const Eigen::Vector3f& to) -> bool {
      auto b = snap(to);
      if (!b.ok()) return false;
      keep(b->polygon);
      auto path = navmesh_.StraightPathAvoiding(from_point, *b, excluded);
      if (!path.ok()) return false;
      for (size_t i = 1; i < path->size(); ++i) spliced.push_back((*path)[i]);
      if (path->size() < 2) spliced.push_back(b->position);
      from_point = *b;
      return true;
    };
    for (int k : inside) {
      if (PoseBlocked(route_[waypoint_index_[k]], Eigen::Vector3f::UnitX()) ||
          !leg(route_[waypoint_index_[k]])) {
        skipped_[k] = 1;
        events.push_back({MonitorEvent::kSkipped, k,
                          "unreachable: an obstacle blocks every way to this waypoint"});
        continue;
      }
      new_index.emplace_back(k, spliced.size() - 1);
    }
    ok = leg(route_[last]);
    if (!ok) {
      // The far end cannot be reached: skip the waypoints in the way until one can be reached
      // again (or none is left, and the route ends before the obstacle).
      bool reached = false;
      for (int k = next_; k < waypoint_count(); ++k) {
        if (skipped_[k] || waypoint_index_[k] <= first) continue;
        if (waypoint_index_[k] > last) {  // continue from the last anchor reached
          if (leg(route_[waypoint_index_[k]])) {
            last = waypoint_index_[k];
            new_index.emplace_back(k, spliced.size() - 1);
            reached = true;
            break;
          }
        }
        skipped_[k] = 1;
        events.push_back({MonitorEvent::kSkipped, k, "unreachable: the way there is blocked"});
      }
      if (!reached) last = route_.size() - 1;  // the route ends at the last anchor reached
    }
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
    double replanned_m = 0;
    for (size_t i = base; i < tail; ++i) replanned_m += (route_[i] - route_[i - 1]).norm();
    events.push_back({MonitorEvent::kReplanned, next_,
                      absl::StrFormat("obstacle on the route near (%.2f, %.2f); %.1f m replanned",
                                      route_[first].x(), route_[first].y(), replanned_m)});
    from = first;  // check the new stretch too
  }
  return events;
}

}  // namespace covplan
