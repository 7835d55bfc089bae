#include "core/plan/mission_time.h"

#include <algorithm>
#include <cmath>

#include "absl/container/flat_hash_map.h"
#include "core/route/path_costs.h"
#include "core/util/stages.h"

namespace covplan {
namespace {

// The tour over the current stops (point 0 = the start first), as point indices.
absl::StatusOr<std::vector<uint32_t>> Tour(const CostMatrix& all,
                                           const std::vector<uint32_t>& stops,
                                           const TspOptions& tsp, double* cost) {
  CostMatrix sub(stops.size());
  for (size_t i = 0; i < stops.size(); ++i) {
    for (size_t j = 0; j < stops.size(); ++j) sub.at(i, j) = all(stops[i], stops[j]);
  }
  TspOptions o = tsp;
  if (o.solver == TspSolver::kExact && stops.size() > kMaxExactTspWaypoints + 1) {
    o.solver = TspSolver::kIls;
  }
  auto t = SolveTsp(sub, o);
  if (!t.ok()) return t.status();
  *cost = t->cost;
  std::vector<uint32_t> order;
  for (uint32_t k : t->order) order.push_back(stops[k]);
  return order;
}

}  // namespace

absl::StatusOr<MissionSearch> ImproveMissionTime(const ModelBundle& bundle,
                                                 const CandidateSet& candidates,
                                                 const VisibilitySets& visible, size_t target_count,
                                                 const std::vector<uint32_t>& chosen,
                                                 size_t required, const MissionOptions& o,
                                                 Context& ctx) {
  if (!(o.speed_mps > 0) || !std::isfinite(o.speed_mps) || !(o.scan_time_s >= 0) ||
      !std::isfinite(o.scan_time_s)) {
    return absl::InvalidArgumentError("mission time needs speed_mps > 0 and scan_time_s >= 0");
  }
  const auto& cand = candidates.candidates;
  // Points: the start, the chosen stops, and each stop's nearest other candidates on its storey.
  std::vector<NavPoint> points{candidates.start};
  std::vector<int64_t> candidate_of{-1};
  absl::flat_hash_map<uint32_t, uint32_t> point_of;
  auto add_point = [&](uint32_t c) {
    auto [it, inserted] = point_of.try_emplace(c, static_cast<uint32_t>(points.size()));
    if (inserted) {
      points.push_back(NavPoint{cand[c].polygon, cand[c].base.position});
      candidate_of.push_back(c);
    }
    return it->second;
  };
  std::vector<char> is_chosen(cand.size(), 0);
  for (uint32_t c : chosen) is_chosen[c] = 1;
  std::vector<uint32_t> stops{0};                   // point indices
  std::vector<std::vector<uint32_t>> alternatives;  // per slot (a stop's place), point indices
  for (uint32_t c : chosen) stops.push_back(add_point(c));
  for (uint32_t c : chosen) {
    std::vector<std::pair<float, uint32_t>> near;
    for (uint32_t d = 0; d < cand.size(); ++d) {
      if (is_chosen[d] || cand[d].storey != cand[c].storey || visible[d].empty()) continue;
      near.push_back({(cand[d].base.position - cand[c].base.position).squaredNorm(), d});
    }
    const size_t k =
        std::min<size_t>(near.size(), static_cast<size_t>(std::max(o.alternatives, 0)));
    std::partial_sort(near.begin(), near.begin() + static_cast<ptrdiff_t>(k), near.end());
    std::vector<uint32_t> slot;
    for (size_t i = 0; i < k; ++i) slot.push_back(add_point(near[i].second));
    alternatives.push_back(std::move(slot));
  }
  const PathCosts costs = ComputePathCosts(*bundle.navmesh, points, ctx, stages::kMission);
  if (auto s = ctx.CheckCancelled(stages::kMission); !s.ok()) return s;
  const CostMatrix& d = costs.costs;

  // Coverage bookkeeping over targets.
  std::vector<uint32_t> count(target_count, 0);
  size_t covered = 0;
  for (uint32_t c : chosen) {
    for (uint32_t t : visible[c]) covered += count[t]++ == 0;
  }
  if (covered < required) {
    return absl::InvalidArgumentError("the selection does not cover the required targets");
  }
  // slot_of[point] for points that are stops now.
  absl::flat_hash_map<uint32_t, size_t> slot_of;
  for (size_t i = 1; i < stops.size(); ++i) slot_of[stops[i]] = i - 1;

  MissionSearch out;
  double tour_cost = 0;
  auto order = Tour(d, stops, o.tsp, &tour_cost);
  if (!order.ok()) return order.status();
  out.mission_time_before_s = MissionTime(tour_cost, stops.size() - 1, o.speed_mps, o.scan_time_s);
  std::vector<char> own(target_count, 0);
  auto path_cost = [&](const std::vector<uint32_t>& tour) {
    double c = 0;
    for (size_t k = 1; k < tour.size(); ++k) c += d(tour[k - 1], tour[k]);
    if (o.tsp.return_to_start && tour.size() > 1) c += d(tour.back(), tour.front());
    return c;
  };
  // Passes over the tour in its order, each move judged on its own legs of the current tour
  // (a moved stop keeps its place, a dropped one leaves it); then the order is solved again.
  std::vector<uint32_t> tour = *order;
  for (int pass = 0; pass < 10 && !ctx.cancelled(); ++pass) {
    bool changed = false;
    for (size_t k = 1; k < tour.size();) {
      const uint32_t s = tour[k], prev = tour[k - 1];
      // The leg after it: to the next stop, or back to the start on a closed route.
      const bool has_next = k + 1 < tour.size() || o.tsp.return_to_start;
      const uint32_t next = k + 1 < tour.size() ? tour[k + 1] : tour[0];
      const auto sc = static_cast<uint32_t>(candidate_of[s]);
      size_t own_count = 0;
      for (uint32_t t : visible[sc]) {
        own[t] = count[t] == 1;
        own_count += own[t];
      }
      const double legs = d(prev, s) + (has_next ? d(s, next) : 0.0);
      auto take_out = [&] {
        for (uint32_t t : visible[sc]) {
          own[t] = 0;
          covered -= --count[t] == 0;
        }
        stops.erase(std::find(stops.begin(), stops.end(), s));
      };
      if (covered - own_count >= required) {
        // (a) the others cover enough without it: one scan and its detour fewer.
        take_out();
        slot_of.erase(s);
        tour.erase(tour.begin() + static_cast<ptrdiff_t>(k));
        ++out.dropped;
        changed = true;
        continue;
      }
      // (b) the nearby candidate that keeps coverage with the shortest legs.
      double best_delta = -0.01;
      uint32_t best = 0;
      for (uint32_t alt : alternatives[slot_of.at(s)]) {
        if (slot_of.contains(alt)) continue;  // already a stop
        const double delta = d(prev, alt) + (has_next ? d(alt, next) : 0.0) - legs;
        if (!(delta < best_delta)) continue;
        size_t regained = 0;
        for (uint32_t t : visible[candidate_of[alt]]) regained += count[t] == 0 || own[t];
        if (covered - own_count + regained < required) continue;
        best_delta = delta;
        best = alt;
      }
      if (best != 0) {
        const size_t slot = slot_of.at(s);
        take_out();
        slot_of.erase(s);
        for (uint32_t t : visible[candidate_of[best]]) covered += count[t]++ == 0;
        stops.push_back(best);
        slot_of[best] = slot;
        tour[k] = best;
        ++out.moved;
        changed = true;
      } else {
        for (uint32_t t : visible[sc]) own[t] = 0;
      }
      ++k;
    }
    if (!changed) break;
    double solved_cost = 0;
    auto solved = Tour(d, stops, o.tsp, &solved_cost);
    if (!solved.ok()) return solved.status();
    if (solved_cost < path_cost(tour)) tour = *std::move(solved);
  }
  tour_cost = path_cost(tour);
  out.mission_time_after_s = MissionTime(tour_cost, stops.size() - 1, o.speed_mps, o.scan_time_s);
  for (size_t i = 1; i < stops.size(); ++i) {
    out.chosen.push_back(static_cast<uint32_t>(candidate_of[stops[i]]));
  }
  return out;
}

}  // namespace covplan
