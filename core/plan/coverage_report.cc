#include "core/plan/coverage_report.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <map>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/model/bim_semantics.h"
#include "core/plan/internal/unreachable_diagnosis.h"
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

}  // namespace

v1::CoverageReport BuildCoverageReport(const ModelBundle& b, const ViewpointResult& r,
                                       Context& ctx) {
  v1::CoverageReport report;
  const size_t n = b.targets.size();
  const double m2_per_target = n == 0 ? 0.0 : b.manifest.stats().target_area_m2() / n;
  report.set_target_count(static_cast<uint32_t>(n));
  report.set_target_area_m2(b.manifest.stats().target_area_m2());

  const std::vector<char> observable = r.rewards.visible.Seen(n);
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
    auto [reason, limit] =
        internal::DiagnoseUnreachable(b, part, start_storey, reached[part.storey] > 0);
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
