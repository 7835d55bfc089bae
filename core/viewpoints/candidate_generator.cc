#include "core/viewpoints/candidate_generator.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_format.h"

namespace covplan {

absl::StatusOr<CandidateCount> CountCandidates(const ModelBundle& bundle,
                                               const Eigen::Vector3f& start,
                                               const CandidateOptions& o,
                                               const SensorModel& sensor) {
  if (!(o.spacing_m > 0) || !std::isfinite(o.spacing_m) || !(o.overlap_factor >= 0) ||
      !std::isfinite(o.overlap_factor) || o.min_count == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "candidate spacing must be > 0 (got %g m), overlap factor >= 0 (got %g), minimum count "
        "> 0",
        o.spacing_m, o.overlap_factor));
  }
  if (!start.allFinite()) return absl::InvalidArgumentError("the start has a non-finite value");
  auto snapped = bundle.navmesh->Snap(start, o.start_tolerance_m);
  if (!snapped.ok()) {
    return absl::InvalidArgumentError("start " + std::string(snapped.status().message()));
  }
  CandidateCount count;
  count.start = *snapped;
  count.reachable = bundle.navmesh->ReachableFrom(snapped->polygon);
  count.reachable_area_m2 = bundle.navmesh->Area(count.reachable);
  const double wanted = std::ceil(count.reachable_area_m2 / (o.spacing_m * o.spacing_m));
  count.position_count = static_cast<size_t>(std::clamp<double>(
      wanted, static_cast<double>(o.min_count), static_cast<double>(o.max_count)));
  count.yaws =
      o.overlap_factor > 0
          ? static_cast<int>(std::ceil(o.overlap_factor * 360.0 / sensor.horizontal_fov_deg - 1e-9))
          : 1;
  return count;
}

absl::StatusOr<CandidateSet> GenerateCandidates(const ModelBundle& bundle,
                                                const Eigen::Vector3f& start,
                                                const CandidateOptions& o,
                                                const SensorModel& sensor, const Pose3& mount) {
  auto count = CountCandidates(bundle, start, o, sensor);
  if (!count.ok()) return count.status();
  CandidateSet set;
  set.start = count->start;
  set.reachable_area_m2 = count->reachable_area_m2;
  set.position_count = count->position_count;
  const std::vector<NavPoint> positions =
      bundle.navmesh->SampleByArea(count->reachable, set.position_count, o.seed);
  set.candidates = CandidatesAt(bundle, positions, count->yaws, mount);
  return set;
}

std::vector<Candidate> CandidatesAt(const ModelBundle& bundle,
                                    const std::vector<NavPoint>& positions, int yaws,
                                    const Pose3& mount) {
  std::vector<Candidate> out;
  out.reserve(positions.size() * yaws);
  for (uint32_t i = 0; i < positions.size(); ++i) {
    for (int y = 0; y < yaws; ++y) {
      Candidate c;
      c.base.position = positions[i].position;
      c.base.rotation = RotationFromRpyDeg(0, 0, 360.0 * y / yaws);
      c.sensor = c.base * mount;
      c.position_index = i;
      c.polygon = positions[i].polygon;
      c.storey = StoreyOf(bundle.storeys, c.base.position.z());
      out.push_back(c);
    }
  }
  return out;
}

double UnderRoofShare(const ModelBundle& bundle, const NavPolygon& poly) {
  constexpr float kRoofSearch_m = 30.0f;
  if (bundle.rays == nullptr) return 1.0;
  int covered = 0, samples = 0;
  auto probe = [&](const Eigen::Vector3f& p) {
    ++samples;
    if (bundle.rays->FirstHit(p + Eigen::Vector3f(0, 0, 0.1f), Eigen::Vector3f::UnitZ(),
                              kRoofSearch_m) >= 0) {
      ++covered;
    }
  };
  probe(poly.centroid);
  for (const auto& v : poly.vertices) probe(0.5f * (poly.centroid + v));
  return static_cast<double>(covered) / samples;
}

absl::StatusOr<Eigen::Vector3f> DefaultStart(const ModelBundle& bundle) {
  const auto polygons = bundle.navmesh->Polygons();
  constexpr double kMinIndoor_m2 = 2.0;
  std::vector<double> indoor(polygons.size());
  for (size_t i = 0; i < polygons.size(); ++i) indoor[i] = UnderRoofShare(bundle, polygons[i]);
  // The storeys holding much of the target first (a plan of Level 2 starts on Level 2; the
  // underside of its floor slab, on Level 1, does not count), lowest first.
  std::vector<size_t> targets_on(bundle.storeys.size(), 0), order;
  for (const TargetPoint& t : bundle.targets) {
    if (t.storey >= 0 && t.storey < static_cast<int>(targets_on.size())) ++targets_on[t.storey];
  }
  const size_t most =
      targets_on.empty() ? 0 : *std::max_element(targets_on.begin(), targets_on.end());
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t s = 0; s < bundle.storeys.size(); ++s) {
      if ((4 * targets_on[s] >= most && most > 0) == (pass == 0)) order.push_back(s);
    }
  }
  for (size_t storey : order) {
    // Connected components of this storey's polygons, by walkable area under a roof (a site
    // slab or a patio is no place to start an inside plan), then by walkable area.
    std::set<uint64_t> done;
    std::pair<double, double> best_score{0, 0};
    std::vector<uint64_t> best_component;
    for (const auto& poly : polygons) {
      if (StoreyOf(bundle.storeys, poly.centroid.z()) != static_cast<int>(storey) ||
          done.count(poly.ref)) {
        continue;
      }
      const auto component = bundle.navmesh->ReachableFrom(poly.ref);
      done.insert(component.begin(), component.end());
      std::pair<double, double> score{0, 0};
      for (size_t i = 0; i < polygons.size(); ++i) {
        if (!std::binary_search(component.begin(), component.end(), polygons[i].ref)) continue;
        score.first += indoor[i] * polygons[i].area_m2;
        score.second += polygons[i].area_m2;
      }
      // A strip under a lintel or a canopy is not an inside.
      if (score.first < kMinIndoor_m2) score.first = 0;
      if (score > best_score) {
        best_score = score;
        best_component = component;
      }
    }
    if (best_score.second <= 0) continue;
    // The component's area-weighted centre (of its part under a roof, where it has one), then
    // the polygon centre nearest to it among those mostly under a roof.
    const bool under_roof = best_score.first > 0;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double total = 0;
    std::vector<const NavPolygon*> members, inside;
    for (size_t i = 0; i < polygons.size(); ++i) {
      const NavPolygon& poly = polygons[i];
      if (!std::binary_search(best_component.begin(), best_component.end(), poly.ref) ||
          StoreyOf(bundle.storeys, poly.centroid.z()) != static_cast<int>(storey)) {
        continue;  // the region may reach other storeys: the start is on this one
      }
      const double w = under_roof ? indoor[i] * poly.area_m2 : poly.area_m2;
      centre += w * poly.centroid.cast<double>();
      total += w;
      members.push_back(&poly);
      if (indoor[i] >= 0.5) inside.push_back(&poly);
    }
    centre /= std::max(total, 1e-12);
    if (under_roof && !inside.empty()) members = std::move(inside);
    const NavPolygon* nearest = *std::min_element(
        members.begin(), members.end(), [&](const NavPolygon* a, const NavPolygon* b) {
          return (a->centroid.cast<double>() - centre).squaredNorm() <
                 (b->centroid.cast<double>() - centre).squaredNorm();
        });
    return nearest->centroid;
  }
  return absl::FailedPreconditionError(
      "the model has no traversable floor for this robot, so there is no start");
}

}  // namespace covplan
