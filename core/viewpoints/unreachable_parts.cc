#include "core/viewpoints/unreachable_parts.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "core/util/stages.h"

namespace covplan {

absl::StatusOr<std::vector<UnreachablePart>> FindUnreachableParts(
    const ModelBundle& bundle, const std::vector<uint64_t>& reachable, const SensorModel& sensor,
    const Pose3& mount, int yaws, const SelfOcclusionMask* mask,
    const VisibilityOptions& visibility, const UnreachablePartOptions& options, uint64_t seed,
    Context& ctx) {
  const std::vector<NavPolygon> polygons = bundle.navmesh->Polygons();
  std::unordered_map<uint64_t, size_t> index;
  for (size_t i = 0; i < polygons.size(); ++i) index.emplace(polygons[i].ref, i);
  std::vector<double> under_roof_share(polygons.size());
  double roofed_m2 = 0;
  for (size_t i = 0; i < polygons.size(); ++i) {
    under_roof_share[i] = UnderRoofShare(bundle, polygons[i]);
    roofed_m2 += under_roof_share[i] * polygons[i].area_m2;
  }
  // A model without roofs or ceilings (walls and floors only) has no outside to tell apart.
  const double min_under_roof = roofed_m2 < 10.0 ? 0.0 : options.min_under_roof;
  std::unordered_set<uint64_t> done(reachable.begin(), reachable.end());
  std::vector<UnreachablePart> parts;
  for (const NavPolygon& poly : polygons) {
    if (done.contains(poly.ref)) continue;
    UnreachablePart part;
    part.polygons = bundle.navmesh->ReachableFrom(poly.ref);
    done.insert(part.polygons.begin(), part.polygons.end());
    double under_roof = 0;
    Eigen::Vector3d middle = Eigen::Vector3d::Zero();
    for (uint64_t ref : part.polygons) {
      const size_t i = index.at(ref);
      const NavPolygon& p = polygons[i];
      part.area_m2 += p.area_m2;
      under_roof += p.area_m2 * under_roof_share[i];
      middle += p.area_m2 * p.centroid.cast<double>();
    }
    if (part.area_m2 < options.min_area_m2 || under_roof < min_under_roof * part.area_m2) {
      continue;
    }
    middle /= part.area_m2;
    double best = INFINITY;
    for (uint64_t ref : part.polygons) {
      const NavPolygon& p = polygons[index.at(ref)];
      const double d = (p.centroid.cast<double>() - middle).squaredNorm();
      if (d < best) best = d, part.centre = p.centroid;
    }
    part.storey = StoreyOf(bundle.storeys, part.centre.z());
    parts.push_back(std::move(part));
  }
  std::sort(parts.begin(), parts.end(), [](const UnreachablePart& a, const UnreachablePart& b) {
    return a.area_m2 > b.area_m2;
  });
  if (parts.size() > options.max_parts) parts.resize(options.max_parts);
  if (parts.empty()) return parts;

  // What each part would see: candidates on it, the request's checks, for all parts in one
  // reward computation (its target index is built once). Its progress is this stage's.
  std::vector<Candidate> candidates;
  std::vector<size_t> first(parts.size() + 1, 0);  // part k's candidates: [first[k], first[k+1])
  for (size_t k = 0; k < parts.size(); ++k) {
    const UnreachablePart& part = parts[k];
    const size_t count = std::clamp<size_t>(
        static_cast<size_t>(std::ceil(part.area_m2 / (options.spacing_m * options.spacing_m))), 4,
        options.max_candidates);
    const std::vector<Candidate> on_part = CandidatesAt(
        bundle, bundle.navmesh->SampleByArea(part.polygons, count, seed + k), yaws, mount);
    candidates.insert(candidates.end(), on_part.begin(), on_part.end());
    first[k + 1] = candidates.size();
  }
  Context relay(nullptr, [&ctx](const ProgressReport& r) {
    ProgressReport relayed = r;
    relayed.stage = stages::kReachability;
    relayed.fraction = r.fraction * 0.999;
    ctx.Progress(relayed);
  });
  relay.set_cancel_token(ctx.cancel_token());
  auto rewards = ComputeRewards(bundle, candidates, sensor, mask, visibility, relay);
  if (auto s = ctx.CheckCancelled(stages::kReachability); !s.ok()) return s;
  if (!rewards.ok()) return rewards.status();
  for (size_t k = 0; k < parts.size(); ++k) {
    UnreachablePart& part = parts[k];
    for (size_t c = first[k]; c < first[k + 1]; ++c) {
      const VisibilitySet v = rewards->visible[c];
      part.visible.insert(part.visible.end(), v.begin(), v.end());
    }
    std::sort(part.visible.begin(), part.visible.end());
    part.visible.erase(std::unique(part.visible.begin(), part.visible.end()), part.visible.end());
  }
  return parts;
}

}  // namespace covplan
