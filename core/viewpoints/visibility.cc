#include "core/viewpoints/visibility.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/util/parallel_for.h"
#include "core/util/stages.h"
#include "core/viewpoints/internal/radix_sort.h"
#include "core/viewpoints/slab_cull.h"
#include "core/viewpoints/target_index.h"

namespace covplan {
namespace {

constexpr const char* kNames[kCheckCount] = {
    "range_fov",        "self_mask",         "backface_normal",        "backface_sdf",
    "occlusion_embree", "occlusion_octomap", "backface_sdf_components"};

// Candidate indices sorted by the Morton code (x, y, z bits interleaved) of their sensor
// position on cells of cell_m; ties by index.
std::vector<uint32_t> SpatialOrder(const std::vector<Candidate>& candidates, double cell_m) {
  std::vector<uint32_t> order(candidates.size());
  if (candidates.empty()) return order;
  Eigen::Vector3f lo = candidates[0].sensor.position;
  for (const Candidate& c : candidates) lo = lo.cwiseMin(c.sensor.position);
  auto spread = [](uint64_t v) {  // the low 21 bits to every third bit of 63
    v &= 0x1FFFFF;
    v = (v | v << 32) & 0x1F00000000FFFFull;
    v = (v | v << 16) & 0x1F0000FF0000FFull;
    v = (v | v << 8) & 0x100F00F00F00F00Full;
    v = (v | v << 4) & 0x10C30C30C30C30C3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  std::vector<std::pair<uint64_t, uint32_t>> keyed(candidates.size());
  for (uint32_t i = 0; i < candidates.size(); ++i) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double q = (candidates[i].sensor.position[a] - lo[a]) / cell_m;
      key |= spread(static_cast<uint64_t>(std::isfinite(q) ? std::clamp(q, 0.0, 2097151.0) : 0.0))
             << a;
    }
    keyed[i] = {key, i};
  }
  std::sort(keyed.begin(), keyed.end());
  for (size_t k = 0; k < keyed.size(); ++k) order[k] = keyed[k].second;
  return order;
}

}  // namespace

const char* CheckName(Check check) { return kNames[static_cast<int>(check)]; }

absl::StatusOr<Check> ParseCheck(const std::string& name) {
  for (int i = 0; i < kCheckCount; ++i) {
    if (name == kNames[i]) return static_cast<Check>(i);
  }
  return absl::InvalidArgumentError(
      absl::StrFormat("unknown visibility check '%s' (known: %s)", name,
                      absl::StrJoin(std::begin(kNames), std::end(kNames), ", ")));
}

std::vector<Check> DefaultChecks() {
  // Cheapest first: the normal test is one dot product, the mask lookup an atan2 and a log.
  return {Check::kRangeFov, Check::kBackfaceNormal, Check::kSelfMask, Check::kOcclusionEmbree};
}

absl::StatusOr<RewardResult> ComputeRewards(const ModelBundle& bundle,
                                            const std::vector<Candidate>& candidates,
                                            const SensorModel& sensor,
                                            const SelfOcclusionMask* mask,
                                            const VisibilityOptions& options, Context& ctx) {
  for (Check c : options.checks) {
    if (c == Check::kSelfMask && mask == nullptr) {
      return absl::InvalidArgumentError("the self_mask check needs a robot body mask");
    }
  }
  const std::vector<TargetPoint>& targets = bundle.targets;
  const TargetIndex index(targets, 1.0);
  const octomap::OcTree* tree = bundle.occupancy.get();
  const double octomap_threshold =
      std::sqrt(3.0) / 2.0 * tree->getResolution() + options.octomap_tolerance_m;
  const auto max_range = static_cast<float>(sensor.max_range_m);

  RewardResult result;
  result.chain = options.checks;
  result.visible = VisibilitySets(candidates.size());
  std::vector<CheckStats> per_candidate(candidates.size());

  const FovTest in_fov(sensor);
  // A target by its position and normal (the index keeps both in cell order); world_to_sensor:
  // the transpose of the candidate's sensor rotation, once per candidate.
  auto visible = [&](const Candidate& cand, const Eigen::Matrix3f& world_to_sensor,
                     const Eigen::Vector3f& position, const Eigen::Vector3f& normal, CheckStats& st,
                     const std::vector<Check>& chain) {
    const Eigen::Vector3f& c = cand.sensor.position;
    const Eigen::Vector3f to_sensor = c - position;
    for (Check check : chain) {
      const int k = static_cast<int>(check);
      ++st.tested[k];
      bool ok = true;
      switch (check) {
        case Check::kRangeFov:
          ok = in_fov(world_to_sensor * (-to_sensor));
          break;
        case Check::kSelfMask:
          ok = !mask->Blocked(world_to_sensor * (-to_sensor));
          break;
        case Check::kBackfaceNormal:
          ok = normal.isZero() || normal.dot(to_sensor) > 0;
          break;
        case Check::kBackfaceSdf: {
          float d;
          Eigen::Vector3f g;
          ok = !bundle.distance_field.DistanceAndGradient(position, &d, &g) || g.dot(to_sensor) > 0;
          break;
        }
        case Check::kBackfaceSdfComponents: {
          float d;
          Eigen::Vector3f g;
          if (bundle.distance_field.DistanceAndGradient(position, &d, &g)) {
            for (int a = 0; a < 3 && ok; ++a) ok = g[a] * to_sensor[a] >= 0;
          }
          break;
        }
        case Check::kOcclusionEmbree:
          ok = !bundle.rays->Occluded(c, position, options.embree_end_epsilon_m);
          break;
        case Check::kOcclusionOctomap: {
          const float r = to_sensor.norm();
          octomap::point3d end;
          const octomap::point3d origin(c.x(), c.y(), c.z());
          const octomap::point3d dir(-to_sensor.x(), -to_sensor.y(), -to_sensor.z());
          ok = tree->castRay(origin, dir, end, /*ignoreUnknownCells=*/true, r + 0.1) &&
               (Eigen::Vector3f(end.x(), end.y(), end.z()) - position).norm() <= octomap_threshold;
          break;
        }
      }
      if (!ok) return false;
      ++st.passed[k];
    }
    return true;
  };

  // When the chain's last check is the Embree occlusion test, the checks before it run per
  // target and the survivors are traced together as one coherent ray stream per candidate.
  const bool batch_embree =
      !options.checks.empty() && options.checks.back() == Check::kOcclusionEmbree;
  VisibilityOptions pre_options = options;
  if (batch_embree) pre_options.checks.pop_back();
  const std::vector<Check>& pre_checks = pre_options.checks;

  // Coarsened cells (a model spread over kilometres) would hide their own inner walls' far
  // sides from every sample: no cull then.
  const bool cull =
      batch_embree && options.cull_samples > 0 && !options.only_targets && index.cell_m() <= 1.0;
  const size_t samples = static_cast<size_t>(std::max(options.cull_samples, 0));
  const int k_embree = static_cast<int>(Check::kOcclusionEmbree);
  // The cull's sample targets per cell of the index: the extremes along each axis, then ids
  // spread over the cell, up to cull_samples; none for cells of at most 2 × cull_samples
  // targets (tracing them all costs little more).
  std::vector<uint32_t> sample_start, sample_ids;
  // The slab cull (slab_cull.h) needs each cell's box: the box of its targets, 24 bytes a cell,
  // so only for grids of at most 8 M cells.
  const bool slab_cull = cull && index.cell_count() <= (size_t{8} << 20);
  std::vector<Eigen::Vector3f> cell_lo, cell_hi;
  std::optional<SlabCull> slabs;
  if (slab_cull) {
    const auto& box = bundle.manifest.stats().bbox();
    slabs.emplace(*bundle.rays, bundle.storeys, Eigen::Vector2d(box.min().x(), box.min().y()),
                  Eigen::Vector2d(box.max().x(), box.max().y()));
    cell_lo.resize(index.cell_count());
    cell_hi.resize(index.cell_count());
    for (size_t c = 0; c < index.cell_count(); ++c) {
      const TargetIndex::CellPoint* p = index.cell_points(c);
      if (index.cell_size(c) == 0) continue;
      cell_lo[c] = cell_hi[c] = p[0].position;
      for (size_t k = 1; k < index.cell_size(c); ++k) {
        cell_lo[c] = cell_lo[c].cwiseMin(p[k].position);
        cell_hi[c] = cell_hi[c].cwiseMax(p[k].position);
      }
    }
  }
  if (cull) {
    sample_start.assign(index.cell_count() + 1, 0);
    std::vector<uint32_t> picked;
    for (size_t c = 0; c < index.cell_count(); ++c) {
      const uint32_t* ids = index.cell_begin(c);
      const size_t n = index.cell_size(c);
      picked.clear();
      if (n > 2 * samples) {
        for (int a = 0; a < 3; ++a) {
          auto [lo, hi] = std::minmax_element(ids, ids + n, [&](uint32_t x, uint32_t y) {
            return targets[x].position[a] < targets[y].position[a];
          });
          picked.push_back(*lo);
          picked.push_back(*hi);
        }
        const size_t spread = samples > 6 ? samples - 6 : 0;
        for (size_t k = 0; k < spread; ++k) picked.push_back(ids[(2 * k + 1) * n / (2 * spread)]);
        std::sort(picked.begin(), picked.end());
        picked.erase(std::unique(picked.begin(), picked.end()), picked.end());
      }
      sample_ids.insert(sample_ids.end(), picked.begin(), picked.end());
      sample_start[c + 1] = static_cast<uint32_t>(sample_ids.size());
    }
  }
  // One candidate's working lists, kept per thread from candidate to candidate (a candidate's
  // lists run to 10^4-10^5 entries).
  struct Buffers {
    std::vector<uint32_t> out, survivors, sort_scratch;
    std::vector<Eigen::Vector3f> survivor_points, points;
    std::vector<uint8_t> occluded;
  };
  // The occlusion_embree check of b.survivors (which passed the checks before it), as one
  // coherent ray stream from the sensor; the visible ones go to b.out.
  auto TraceSurvivors = [&](const Eigen::Vector3f& origin, CheckStats& st, Buffers& b) {
    b.occluded.resize(b.survivors.size());
    bundle.rays->OccludedFrom(origin, b.survivor_points.data(), b.survivor_points.size(),
                              options.embree_end_epsilon_m, b.occluded.data());
    st.tested[k_embree] += b.survivors.size();
    for (size_t k = 0; k < b.survivors.size(); ++k) {
      if (!b.occluded[k]) {
        b.out.push_back(b.survivors[k]);
        ++st.passed[k_embree];
      }
    }
  };
  // The culled chain for one candidate: per cell of the index, the cull's sample rays where
  // the cell has them, then for the cells not culled the checks before occlusion_embree per
  // target, and one ray stream for every survivor.
  auto CullAndTrace = [&](const Candidate& cand, const Eigen::Matrix3f& world_to_sensor,
                          CheckStats& st, Buffers& b) {
    const Eigen::Vector3f& origin = cand.sensor.position;
    const float r2 = max_range * max_range;
    index.ForEachCellWithin(origin, max_range, [&](size_t cell, const uint32_t* ids, size_t n) {
      if (slabs && slabs->Hides(origin, cell_lo[cell], cell_hi[cell])) {
        st.culled += n;
        st.slab_culled += n;
        return;
      }
      const uint32_t s0 = sample_start[cell], s1 = sample_start[cell + 1];
      if (s1 > s0) {
        b.points.resize(s1 - s0);
        for (uint32_t k = s0; k < s1; ++k) b.points[k - s0] = targets[sample_ids[k]].position;
        b.occluded.resize(s1 - s0);
        bundle.rays->OccludedFrom(origin, b.points.data(), b.points.size(), options.cull_margin_m,
                                  b.occluded.data());
        st.cull_rays += s1 - s0;
        if (std::all_of(b.occluded.begin(), b.occluded.end(), [](uint8_t o) { return o != 0; })) {
          st.culled += n;
          return;
        }
      }
      const TargetIndex::CellPoint* p = index.cell_points(cell);
      for (size_t k = 0; k < n; ++k) {
        if ((p[k].position - origin).squaredNorm() <= r2 &&
            visible(cand, world_to_sensor, p[k].position, p[k].normal, st, pre_checks)) {
          b.survivors.push_back(ids[k]);
          b.survivor_points.push_back(p[k].position);
        }
      }
    });
    TraceSurvivors(origin, st, b);
  };

  // Chunks of candidates in parallel, progress between chunks; cancellation is looked at before
  // each candidate. Candidates run in the Z-order of their sensor positions on 2 m cells:
  // neighbours one after the other, so the targets one reads are mostly still in the cache from
  // the one before (the candidates come in random order). The results are per candidate,
  // whatever the order.
  const std::vector<uint32_t> order = SpatialOrder(candidates, 2.0);
  constexpr size_t kChunk = 64;
  for (size_t begin = 0; begin < candidates.size(); begin += kChunk) {
    if (ctx.cancelled()) return ctx.CheckCancelled(stages::kReward);
    const size_t end = std::min(candidates.size(), begin + kChunk);
    ParallelFor(begin, end, [&](size_t rank) {
      if (ctx.cancelled()) return;  // a candidate at most runs on after a cancel
      const size_t i = order[rank];
      thread_local Buffers b;
      b.out.clear();
      b.survivors.clear();
      b.survivor_points.clear();
      const Candidate& cand = candidates[i];
      const Eigen::Matrix3f world_to_sensor = cand.sensor.rotation.toRotationMatrix().transpose();
      CheckStats& st = per_candidate[i];
      auto each_within = [&](const auto& f) {
        if (!options.only_targets) {
          index.ForEachWithin(cand.sensor.position, max_range, f);
          return;
        }
        for (uint32_t id : *options.only_targets) {
          if (id < targets.size() &&
              (targets[id].position - cand.sensor.position).norm() <= max_range) {
            f(id);
          }
        }
      };
      if (cull) {
        CullAndTrace(cand, world_to_sensor, st, b);
      } else if (!batch_embree) {
        each_within([&](uint32_t id) {
          const TargetPoint& t = targets[id];
          if (visible(cand, world_to_sensor, t.position, t.normal, st, options.checks)) {
            b.out.push_back(id);
          }
        });
      } else {
        each_within([&](uint32_t id) {
          const TargetPoint& t = targets[id];
          if (visible(cand, world_to_sensor, t.position, t.normal, st, pre_checks)) {
            b.survivors.push_back(id);
            b.survivor_points.push_back(t.position);
          }
        });
        TraceSurvivors(cand.sensor.position, st, b);
      }
      internal::RadixSort(b.out, b.sort_scratch);
      result.visible.Assign(i, b.out);
    });
    ctx.Progress(stages::kReward, end, candidates.size(), "candidates");
  }
  if (ctx.cancelled()) return ctx.CheckCancelled(stages::kReward);
  for (const auto& st : per_candidate) result.stats += st;
  return result;
}

}  // namespace covplan
