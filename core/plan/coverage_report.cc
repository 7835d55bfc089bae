#include "core/plan/coverage_report.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <map>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/model/bim_semantics.h"
#include "core/plan/plan_export.h"
#include "core/viewpoints/candidate_generator.h"

namespace covplan {
namespace {

void SetShare(v1::TargetShare* share, size_t count, double m2_per_target) {
  share->set_target_count(static_cast<uint32_t>(count));
  share->set_area_m2(count * m2_per_target);
}

std::string StoreyLabel(const ModelBundle& b, int storey) {
  if (storey < 0 || storey >= static_cast<int>(b.storeys.size())) return "storey ?";
  return absl::StrFormat("%s (%.2f m)", b.storeys[storey].name, b.storeys[storey].height_m);
}

// A stair or ramp of an IFC model, measured from its triangles.
struct Flight {
  std::string label;  // "IfcStairFlight 'Name' (GlobalId)"
  Eigen::AlignedBox3f box;
  bool ramp = false;
  double rise_m = 0, run_m = 0, width_m = 0, slope_deg = 0, riser_m = 0;
};

std::vector<Flight> MeasureFlights(const ModelBundle& b, double z_lo, double z_hi) {
  // The bundle mesh's element names are the manifest's elements, index for index (IFC input).
  const auto& elements = b.manifest.elements();
  // Per element: its box, and its upward-facing area by height (1 cm bins).
  std::map<uint32_t, std::pair<Eigen::AlignedBox3f, std::map<int, double>>> shape;
  for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
    const uint32_t e = b.mesh.triangle_element[t];
    if (e >= static_cast<uint32_t>(elements.size())) continue;
    const std::string& c = elements[e].ifc_class();
    if (!IfcClassMatches(c, "IfcStair") && !IfcClassMatches(c, "IfcStairFlight") &&
        !IfcClassMatches(c, "IfcRamp") && !IfcClassMatches(c, "IfcRampFlight")) {
      continue;
    }
    auto& [box, treads] = shape[e];
    for (int k = 0; k < 3; ++k) box.extend(b.mesh.corner(t, k));
    const Eigen::Vector3f n = b.mesh.area_normal(t);
    if (n.norm() > 0 && n.z() / n.norm() > 0.9f) {
      treads[static_cast<int>(std::lround(b.mesh.centroid(t).z() / 0.01f))] += 0.5 * n.norm();
    }
  }
  std::vector<Flight> out;
  for (auto& [e, entry] : shape) {
    auto& [box, treads] = entry;
    // Between the two storeys by at least half a metre.
    if (std::min<double>(box.max().z(), z_hi) - std::max<double>(box.min().z(), z_lo) < 0.5) {
      continue;
    }
    const v1::BimElement& el = elements[e];
    Flight f;
    f.box = box;
    f.label = absl::StrFormat("%s '%s' (%s)", el.ifc_class(), el.name(), el.global_id());
    f.ramp = IfcClassMatches(el.ifc_class(), "IfcRamp") ||
             IfcClassMatches(el.ifc_class(), "IfcRampFlight");
    const Eigen::Vector3f size = box.sizes();
    f.rise_m = size.z();
    f.run_m = std::max(size.x(), size.y());
    f.width_m = std::min(size.x(), size.y());
    f.slope_deg = std::atan2(f.rise_m, std::max(f.run_m, 1e-6)) * 180.0 / M_PI;
    // Risers: the median step between treads, a tread being 0.05 m² or more of upward-facing
    // surface at one height (nosings and stringer tops are smaller; neighbouring bins merge).
    std::vector<double> heights;
    int last = INT_MIN;
    double area = 0, weighted = 0;
    auto flush = [&] {
      if (area >= 0.05) heights.push_back(weighted / area);
      area = weighted = 0;
    };
    for (const auto& [bin, a] : treads) {
      if (bin > last + 1) flush();
      area += a;
      weighted += a * bin * 0.01;
      last = bin;
    }
    flush();
    std::vector<double> steps;
    for (size_t i = 1; i < heights.size(); ++i) steps.push_back(heights[i] - heights[i - 1]);
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
      f.riser_m = steps[steps.size() / 2];
    }
    out.push_back(std::move(f));
  }
  return out;
}

// Why the robot cannot reach `part` from a start on `start_storey`: the reason and the limit.
// `storey_reached`: the robot reaches some floor of the part's storey (then no stair is to
// blame).
std::pair<std::string, std::string> Diagnose(const ModelBundle& b, const UnreachablePart& part,
                                             int start_storey, bool storey_reached) {
  const v1::RobotProfile& r = b.manifest.params().robot();
  if (part.storey == start_storey || storey_reached) {
    return {
        absl::StrFormat(
            "no walkable connection to the reached floor of its storey: a closed door%s, an "
            "opening "
            "narrower than the robot (2 x radius_m = %.2f m), or a step higher than "
            "max_step_m %.2f m",
            b.manifest.params().doors() == v1::DOORS_CLOSED ? " (--doors closed keeps them)" : "",
            2 * r.radius_m(), r.max_step_m()),
        ""};
  }
  const double h_start = b.storeys[start_storey].height_m, h_part = part.centre.z();
  const std::vector<Flight> flights =
      b.manifest.elements().empty()
          ? std::vector<Flight>()
          : MeasureFlights(b, std::min(h_start, h_part), std::max(h_start, h_part));
  if (flights.empty()) {
    return {"no stair or ramp connects it to the start's storey for this robot", ""};
  }
  // The flight nearest the part (horizontally) first: the one that would lead there.
  std::vector<Flight> sorted = flights;
  const auto distance = [&](const Flight& f) {
    const Eigen::Vector2f p = part.centre.head<2>();
    const Eigen::Vector2f lo = f.box.min().head<2>(), hi = f.box.max().head<2>();
    return (p.cwiseMax(lo).cwiseMin(hi) - p).norm();
  };
  std::stable_sort(sorted.begin(), sorted.end(),
                   [&](const Flight& a, const Flight& b) { return distance(a) < distance(b); });
  // The navmesh resolves heights to one cell: a riser within a cell of max_step_m may not pass.
  const double cell_m = b.manifest.params().navmesh_cell_height_m();
  std::vector<std::string> within;
  for (const Flight& f : sorted) {
    const std::string shape =
        absl::StrFormat("rises %.2f m over %.2f m (%.0f°)%s", f.rise_m, f.run_m, f.slope_deg,
                        f.riser_m > 0 ? absl::StrFormat(" in risers of %.2f m", f.riser_m) : "");
    if (!f.ramp && f.riser_m > r.max_step_m() - cell_m) {
      return {f.riser_m > r.max_step_m()
                  ? absl::StrFormat("%s %s: higher than max_step_m %.2f m of robot '%s'", f.label,
                                    shape, r.max_step_m(), r.name())
                  : absl::StrFormat("%s %s: within one navmesh height cell (%.2f m) of "
                                    "max_step_m %.2f m of robot '%s', too high for the navmesh "
                                    "(a profile with max_step_m %.2f m climbs it)",
                                    f.label, shape, cell_m, r.max_step_m(), r.name(),
                                    // A riser spans its cells plus one more once voxelised.
                                    (std::ceil(f.riser_m / cell_m - 1e-9) + 1) * cell_m),
              "max_step_m"};
    }
    if (f.width_m < 2 * r.radius_m()) {
      return {absl::StrFormat("%s is %.2f m wide, narrower than 2 x radius_m = %.2f m of robot "
                              "'%s'",
                              f.label, f.width_m, 2 * r.radius_m(), r.name()),
              "radius_m"};
    }
    if (f.ramp && f.slope_deg > r.max_slope_deg()) {
      return {absl::StrFormat("%s %s, steeper than max_slope_deg %.0f° of robot '%s'", f.label,
                              shape, r.max_slope_deg(), r.name()),
              "max_slope_deg"};
    }
    within.push_back(f.label + " " + shape);
  }
  return {absl::StrFormat(
              "its stairs and ramps (%s) are within the robot's step, slope and width limits, "
              "yet the navmesh does not connect them: check the headroom over them (height_m "
              "%.2f m) and their landings",
              absl::StrJoin(within, ", "), r.height_m()),
          "height_m"};
}

}  // namespace

v1::CoverageReport BuildCoverageReport(const ModelBundle& b, const ViewpointResult& r,
                                       Context& ctx) {
  v1::CoverageReport report;
  const size_t n = b.targets.size();
  const double m2_per_target = n == 0 ? 0.0 : b.manifest.stats().target_area_m2() / n;
  report.set_target_count(static_cast<uint32_t>(n));
  report.set_target_area_m2(b.manifest.stats().target_area_m2());

  std::vector<char> observable(n, 0);
  for (const auto& v : r.rewards.visible) {
    for (uint32_t t : v) observable[t] = 1;
  }
  std::vector<int> part_of(n, -1);
  for (size_t p = 0; p < r.unreachable.size(); ++p) {
    for (uint32_t t : r.unreachable[p].visible) {
      if (!observable[t] && part_of[t] < 0) part_of[t] = static_cast<int>(p);
    }
  }
  const std::vector<char>& covered = r.selection.covered_mask;
  size_t n_covered = 0, n_observable = 0, n_unreachable = 0;
  std::vector<size_t> part_targets(r.unreachable.size(), 0);
  for (size_t t = 0; t < n; ++t) {
    n_observable += observable[t];
    n_covered += t < covered.size() && covered[t];
    if (part_of[t] >= 0) ++n_unreachable, ++part_targets[part_of[t]];
  }
  report.set_observable_target_count(static_cast<uint32_t>(n_observable));
  report.set_observable_coverage_ratio(
      n_observable == 0 ? 0.0 : static_cast<double>(n_covered) / n_observable);
  SetShare(report.mutable_covered(), n_covered, m2_per_target);
  SetShare(report.mutable_below_min_reward(), n_observable - n_covered, m2_per_target);
  SetShare(report.mutable_in_unreachable_parts(), n_unreachable, m2_per_target);
  SetShare(report.mutable_not_observable(), n - n_observable - n_unreachable, m2_per_target);

  // Storeys: targets, and the floor reached.
  const std::vector<NavPolygon> polygons = b.navmesh->Polygons();
  std::vector<double> reached(b.storeys.size(), 0.0);
  double start_under_roof = 1.0, roofed_m2 = 0.0;
  for (const NavPolygon& p : polygons) {
    const double share = UnderRoofShare(b, p);
    roofed_m2 += share * p.area_m2;
    if (std::binary_search(r.reachable.begin(), r.reachable.end(), p.ref)) {
      reached[StoreyOf(b.storeys, p.centroid.z())] += p.area_m2;
    }
    if (p.ref == r.candidates.start.polygon) start_under_roof = share;
  }
  const Eigen::Vector3d offset = OriginOffset(b);  // messages speak the model's frame
  std::vector<v1::StoreyCoverage*> storeys;
  for (size_t s = 0; s < b.storeys.size(); ++s) {
    auto* sc = report.add_storeys();
    sc->set_index(static_cast<int>(s));
    sc->set_name(b.storeys[s].name);
    sc->set_elevation_m(b.storeys[s].height_m);
    sc->set_walkable_area_m2(b.storeys[s].walkable_area_m2);
    sc->set_reachable_area_m2(reached[s]);
    storeys.push_back(sc);
  }
  // Elements: by the target mesh's element names; IFC semantics where the model has them.
  // The target mesh keeps the model's element list (target_selection.h), which for IFC is
  // aligned with the manifest's elements; a separate target file has elements of its own.
  const bool bim = b.manifest.params().target().target_file().empty() &&
                   b.target_element_names.size() == static_cast<size_t>(b.manifest.elements_size());
  std::vector<v1::ElementCoverage> elements(b.target_element_names.size());
  for (size_t t = 0; t < n; ++t) {
    const TargetPoint& p = b.targets[t];
    const bool c = t < covered.size() && covered[t];
    if (p.storey >= 0 && p.storey < static_cast<int>(storeys.size())) {
      auto* sc = storeys[p.storey];
      sc->set_target_count(sc->target_count() + 1);
      sc->set_observable_count(sc->observable_count() + observable[t]);
      sc->set_covered_count(sc->covered_count() + c);
    }
    v1::ElementCoverage& e = elements[p.element];
    if (e.target_count() == 0) {
      e.set_element(b.target_element_names[p.element]);
      e.set_storey(p.storey >= 0 && p.storey < static_cast<int>(b.storeys.size())
                       ? b.storeys[p.storey].name
                       : "");
      if (bim) {
        const v1::BimElement& el = b.manifest.elements(p.element);
        e.set_global_id(el.global_id());
        e.set_ifc_class(el.ifc_class());
        e.set_name(el.name());
        if (el.storey() >= 0 && el.storey() < b.manifest.ifc_storeys_size()) {
          e.set_storey(b.manifest.ifc_storeys(el.storey()).name());
        }
      }
    }
    e.set_target_count(e.target_count() + 1);
    e.set_observable_count(e.observable_count() + observable[t]);
    e.set_covered_count(e.covered_count() + c);
  }
  for (auto& e : elements) {
    if (e.target_count() == 0) continue;
    e.set_covered_fraction(static_cast<double>(e.covered_count()) / e.target_count());
    *report.add_elements() = std::move(e);
  }

  // Unreachable parts and why.
  const int start_storey = StoreyOf(b.storeys, r.candidates.start.position.z());
  // A warning each for the largest parts; the rest in one line (all are in the report).
  constexpr int kMaxPartWarnings = 5;
  int warned_parts = 0;
  double rest_m2 = 0;
  int rest = 0;
  for (size_t k = 0; k < r.unreachable.size(); ++k) {
    const UnreachablePart& part = r.unreachable[k];
    auto* u = report.add_unreachable_parts();
    u->set_storey(part.storey);
    u->set_storey_name(b.storeys[part.storey].name);
    u->set_elevation_m(b.storeys[part.storey].height_m);
    u->set_walkable_area_m2(part.area_m2);
    u->mutable_location()->set_x(part.centre.x());
    u->mutable_location()->set_y(part.centre.y());
    u->mutable_location()->set_z(part.centre.z());
    SetShare(u->mutable_targets(), part_targets[k], m2_per_target);
    auto [reason, limit] = Diagnose(b, part, start_storey, reached[part.storey] > 0);
    u->set_reason(reason);
    u->set_limit(limit);
    if (part_targets[k] > 0 && warned_parts >= kMaxPartWarnings) {
      ++rest;
      rest_m2 += part.area_m2;
    }
    if (part_targets[k] > 0 && warned_parts < kMaxPartWarnings) {
      ++warned_parts;
      ctx.Warn(absl::StrFormat(
          "%.0f m² of walkable floor on %s around (%.1f, %.1f) is not reachable from the start "
          "(%.0f m² of target seen only from there): %s",
          part.area_m2, StoreyLabel(b, part.storey), part.centre.x() + offset.x(),
          part.centre.y() + offset.y(), u->targets().area_m2(), reason));
    }
  }

  if (rest > 0) {
    ctx.Warn(absl::StrFormat(
        "%d smaller parts (%.0f m² of walkable floor) are not reachable either: see "
        "coverage.unreachable_parts in plan.json",
        rest, rest_m2));
  }
  // Only for a model with a roof somewhere (a model of walls alone has no inside to miss).
  if (start_under_roof < 0.5 && roofed_m2 >= 10.0) {
    const Eigen::Vector3d s = r.candidates.start.position.cast<double>() + offset;
    ctx.Warn(absl::StrFormat(
        "the start (%.2f, %.2f, %.2f) is outside the building (nothing above it): an inside "
        "plan starts inside (--start)",
        s.x(), s.y(), s.z()));
  }
  if (start_storey >= 0 && start_storey < static_cast<int>(b.storeys.size()) &&
      b.storeys[start_storey].floor_area_m2 > 0 &&
      reached[start_storey] < 0.5 * b.storeys[start_storey].floor_area_m2) {
    ctx.Warn(absl::StrFormat(
        "the robot reaches %.0f m² of the %.0f m² of floor of %s: closed doors (--doors), a "
        "start in a closed room (--start), or a robot too large for the openings?",
        reached[start_storey], b.storeys[start_storey].floor_area_m2,
        StoreyLabel(b, start_storey)));
  }
  if (n_observable > 0 && report.observable_coverage_ratio() < 0.95) {
    ctx.Warn(absl::StrFormat(
        "%.1f %% of what the robot can see is covered, below 95 %%: %d observable targets are "
        "seen only by candidates below the minimum reward (--min-reward) or were left out",
        100 * report.observable_coverage_ratio(), n_observable - n_covered));
  }
  return report;
}

std::string ElementCoverageCsv(const v1::CoverageReport& report) {
  auto quoted = [](const std::string& s) {
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
  };
  std::string csv =
      "element,global_id,ifc_class,name,storey,target_count,observable_count,covered_count,"
      "covered_fraction\n";
  for (const auto& e : report.elements()) {
    csv += absl::StrFormat("%s,%s,%s,%s,%s,%d,%d,%d,%.4f\n", quoted(e.element()),
                           quoted(e.global_id()), quoted(e.ifc_class()), quoted(e.name()),
                           quoted(e.storey()), e.target_count(), e.observable_count(),
                           e.covered_count(), e.covered_fraction());
  }
  return csv;
}

}  // namespace covplan
