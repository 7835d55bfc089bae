#include "core/viewpoints/candidate_refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_format.h"
#include "core/util/stages.h"
#include "core/viewpoints/cover_instance.h"
#include "core/viewpoints/cover_iterated_search.h"
#include "core/viewpoints/cover_local_search.h"
#include "core/viewpoints/cover_max_coverage.h"
#include "core/viewpoints/set_cover.h"
#include "core/viewpoints/viewpoint_stage.h"

namespace covplan {
namespace {

// Floor positions in square cells, for "is a position within d of p on the same floor".
class PositionGrid {
 public:
  explicit PositionGrid(double cell_m) : cell_m_(cell_m) {}
  void Add(const Eigen::Vector3f& p) { cells_[Key(p)].push_back(p); }
  // d_m <= cell_m.
  bool AnyWithin(const Eigen::Vector3f& p, double d_m) const {
    const auto [x, y] = Key(p);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find(std::pair{x + dx, y + dy});
        if (it == cells_.end()) continue;
        for (const Eigen::Vector3f& q : it->second) {
          if ((q - p).head<2>().norm() < d_m && std::abs(q.z() - p.z()) < 1.0f) return true;
        }
      }
    }
    return false;
  }

 private:
  std::pair<int64_t, int64_t> Key(const Eigen::Vector3f& p) const {
    return {static_cast<int64_t>(std::floor(p.x() / cell_m_)),
            static_cast<int64_t>(std::floor(p.y() / cell_m_))};
  }
  double cell_m_;
  absl::flat_hash_map<std::pair<int64_t, int64_t>, std::vector<Eigen::Vector3f>> cells_;
};

}  // namespace

size_t MaxRefinedCandidates(const RefinementOptions& o, size_t base_candidates) {
  if (o.rounds <= 0) return 0;
  const double per_base =
      std::max(o.max_added_per_base, 0.0) * static_cast<double>(base_candidates);
  return std::min(o.max_added, static_cast<size_t>(per_base));
}

size_t RefinementReport::total_added() const {
  size_t n = 0;
  for (size_t a : added) n += a;
  return n;
}

absl::StatusOr<RefinementReport> RefineCandidates(const ModelBundle& bundle,
                                                  const ViewpointRequest& request,
                                                  const RefinementOptions& o, ViewpointResult& r,
                                                  Context& ctx) {
  RefinementReport report;
  const size_t targets = bundle.targets.size();
  report.base_candidates = r.candidates.candidates.size();
  const std::vector<char> base_seen = r.rewards.visible.Seen(targets);
  report.base_observable = static_cast<size_t>(std::count(base_seen.begin(), base_seen.end(), 1));
  const double target = request.selection.coverage_target;
  if (o.rounds <= 0 || !(target > 0) || r.candidates.candidates.empty() ||
      r.candidates.position_count == 0) {
    return report;
  }
  if (o.covers <= 0 || o.directions <= 0 || !(o.ring_share > 0) || o.ring_share > 1 ||
      !(request.candidates.spacing_m > 0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "candidate refinement needs covers > 0 (got %d), directions > 0 (got %d) and a ring "
        "share in (0, 1] (got %g)",
        o.covers, o.directions, o.ring_share));
  }
  const v1::RobotProfile& robot = bundle.manifest.params().robot();
  const SensorModel sensor = ToSensorModel(request.sensor);
  const Pose3 mount = MountPose(robot);
  const size_t yaws = r.candidates.candidates.size() / r.candidates.position_count;
  const double spacing_m = request.candidates.spacing_m;
  PositionGrid grid(spacing_m);
  for (const Candidate& c : r.candidates.candidates) grid.Add(c.base.position);

  const size_t max_added = MaxRefinedCandidates(o, report.base_candidates);
  size_t added = 0;
  CoverInstance instance = BuildCoverInstance(r.rewards.visible, targets);
  for (int round = 1; round <= o.rounds; ++round) {
    const auto round_started = std::chrono::steady_clock::now();
    double search_s = 0;
    // The selection stage's first fifth (the selectors report from 0.2 on).
    ctx.Progress(stages::kSelection, 0.2 * (round - 1) / o.rounds);
    if (instance.nonzeros() >= o.max_nonzeros || added + yaws > max_added) {
      report.size_limited = true;
      break;
    }
    // 1. Quick covers of what there is; their stops pooled in the order found.
    const uint64_t required = RequiredWeight(instance, target);
    std::vector<uint32_t> start = GreedyCover(instance, required, {});
    start = ImproveCover(instance, required, std::move(start), ctx.cancel_token());
    std::vector<uint32_t> pooled;
    std::vector<uint32_t> smallest;
    std::vector<char> in_pool(r.candidates.candidates.size(), 0);
    auto pool = [&](const std::vector<uint32_t>& stops) {
      for (uint32_t c : stops) {
        if (!in_pool[c]) pooled.push_back(c);
        in_pool[c] = 1;
      }
    };
    for (int k = 0; k < o.covers; ++k) {
      IteratedSearchOptions io;
      io.seed = request.seed + 1000 * static_cast<uint64_t>(k) + static_cast<uint64_t>(round);
      io.max_work = o.search_work;
      io.time_limit_s = o.search_time_limit_s;
      io.cancel = ctx.cancel_token();
      const auto search_started = std::chrono::steady_clock::now();
      IteratedSearchResult found = IteratedCoverSearch(instance, required, start, io);
      report.time_limited = report.time_limited || found.time_limited;
      const std::vector<uint32_t> cover = std::move(found.chosen);
      search_s +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - search_started).count();
      if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
      if (k == 0) report.cover.push_back(cover.size());
      if (smallest.empty() || cover.size() < smallest.size()) smallest = cover;
      pool(cover);
    }
    // The smallest cover's max-coverage descent: its cover and its near miss (where one stop
    // fewer would have to stand), pooled after the quick covers' stops.
    CoverDescent descent;
    if (o.near_miss && !smallest.empty()) {
      MaxCoverageOptions mo;
      mo.seed = request.seed + static_cast<uint64_t>(round);
      mo.max_work = o.near_miss_work;
      mo.time_limit_s = o.search_time_limit_s;
      mo.cancel = ctx.cancel_token();
      const auto search_started = std::chrono::steady_clock::now();
      descent = DescendByMaxCoverage(instance, required, smallest, mo);
      report.time_limited = report.time_limited || descent.time_limited;
      search_s +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - search_started).count();
      if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
      pool(descent.cover);
      pool(descent.near_miss);
    }

    // 2. Rings around the pooled stops (turned by half a step each round).
    const double radius_m = spacing_m * std::pow(o.ring_share, round);
    std::vector<NavPoint> positions;
    for (uint32_t c : pooled) {
      const Eigen::Vector3f centre = r.candidates.candidates[c].base.position;
      for (int k = 0; k < o.directions && added + (positions.size() + 1) * yaws <= max_added; ++k) {
        const double a = 2 * std::numbers::pi * (k + 0.5 * (round - 1)) / o.directions;
        const Eigen::Vector3f q =
            centre + Eigen::Vector3f(static_cast<float>(radius_m * std::cos(a)),
                                     static_cast<float>(radius_m * std::sin(a)), 0.0f);
        auto snapped = bundle.navmesh->Snap(q, 0.5 * radius_m);
        if (!snapped.ok() ||
            !std::binary_search(r.reachable.begin(), r.reachable.end(), snapped->polygon) ||
            (snapped->position - q).head<2>().norm() > 0.5 * radius_m ||
            grid.AnyWithin(snapped->position, 0.5 * radius_m)) {
          continue;
        }
        grid.Add(snapped->position);
        positions.push_back(*snapped);
      }
    }
    if (positions.empty()) {
      report.cover.pop_back();  // the round added nothing: as if it had not run
      break;
    }

    // 3. What they see of the base grid's targets.
    std::vector<Candidate> more = CandidatesAt(bundle, positions, static_cast<int>(yaws), mount);
    for (Candidate& c : more) {
      c.position_index += static_cast<uint32_t>(r.candidates.position_count);
    }
    Context quiet;  // not the reward stage's progress: that stage is over
    quiet.set_cancel_token(ctx.cancel_token());
    auto rewards =
        ComputeRewards(bundle, more, sensor, r.self_mask.get(), request.visibility, quiet);
    if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
    if (!rewards.ok()) return rewards.status();
    VisibilitySets kept(more.size());
    std::vector<uint32_t> ids;
    for (size_t c = 0; c < more.size(); ++c) {
      ids.clear();
      for (uint32_t t : rewards->visible[c]) {
        if (base_seen[t]) ids.push_back(t);
      }
      kept.Assign(c, ids);
    }
    const size_t before = r.rewards.visible.size();
    r.rewards.visible.Append(std::move(kept));
    const auto instance_started = std::chrono::steady_clock::now();
    CoverInstance next = BuildCoverInstance(r.rewards.visible, targets);
    const double instance_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - instance_started).count();
    if (next.nonzeros() > kMaxMipNonzeros) {
      // Past the program's limit the selector would have no bound: the round is undone.
      r.rewards.visible.Truncate(before);
      report.cover.pop_back();
      report.size_limited = true;
      break;
    }
    instance = std::move(next);
    r.rewards.stats += rewards->stats;
    r.candidates.candidates.insert(r.candidates.candidates.end(), more.begin(), more.end());
    r.candidates.position_count += positions.size();
    added += more.size();
    report.added.push_back(more.size());
    ctx.Log(
        LogLevel::kInfo,
        absl::StrFormat(
            "selection: refinement round %d: a quick cover of %d stops%s; %d "
            "candidates added on rings of %.2f m around %d stops of %d covers%s; "
            "%.1f s (%.1f s searching, %.1f s for the grown instance)",
            round, report.cover.back(),
            descent.near_miss.empty()
                ? ""
                : absl::StrFormat(", %d by max coverage, whose best %d cover %d of %d targets",
                                  descent.cover.size(), descent.near_miss.size(),
                                  descent.near_miss_covered, required),
            more.size(), radius_m, pooled.size(), o.covers, o.near_miss ? " and the near miss" : "",
            std::chrono::duration<double>(std::chrono::steady_clock::now() - round_started).count(),
            search_s, instance_s));
  }
  return report;
}

}  // namespace covplan
