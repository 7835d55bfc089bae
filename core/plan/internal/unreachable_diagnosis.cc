#include "core/plan/internal/unreachable_diagnosis.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <map>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/model/bim_semantics.h"

namespace covplan::internal {
namespace {

// How far up the headroom is looked for; more counts as open above.
constexpr float kHeadroomLookM = 10.0f;

// A stair or ramp of an IFC model, measured from its triangles.
struct Flight {
  std::string label;  // "IfcStairFlight 'Name' (GlobalId)"
  Eigen::AlignedBox3f box;
  bool ramp = false;
  double rise_m = 0, run_m = 0, width_m = 0, slope_deg = 0, riser_m = 0;
  double headroom_m = -1;  // the lowest clear height over a tread; < 0: not measured
};

std::vector<Flight> MeasureFlights(const ModelBundle& b, double z_lo, double z_hi) {
  // The bundle mesh's element names are the manifest's elements, index for index (IFC input).
  const auto& elements = b.manifest.elements();
  // Per element: its box, and its upward-facing area by height (1 cm bins).
  std::map<uint32_t, std::pair<Eigen::AlignedBox3f, std::map<int, double>>> shape;
  // Per element and tread bin: the clear height over the tread's best spot (its triangles'
  // centroids, looking straight up through the bundle's solid mesh).
  std::map<uint32_t, std::map<int, float>> clear;
  for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
    const uint32_t e = b.mesh.triangle_element[t];
    if (e >= static_cast<uint32_t>(elements.size())) continue;
    if (!IsStairOrRamp(elements[e].ifc_class())) continue;
    auto& [box, treads] = shape[e];
    for (int k = 0; k < 3; ++k) box.extend(b.mesh.corner(t, k));
    const Eigen::Vector3f n = b.mesh.area_normal(t);
    if (n.norm() > 0 && n.z() / n.norm() > 0.9f) {
      const Eigen::Vector3f c = b.mesh.centroid(t);
      const int bin = static_cast<int>(std::lround(c.z() / 0.01f));
      treads[bin] += 0.5 * n.norm();
      if (b.rays != nullptr) {
        constexpr float kAboveM = 0.01f;
        const float hit = b.rays->FirstHit(c + Eigen::Vector3f(0, 0, kAboveM),
                                           Eigen::Vector3f::UnitZ(), kHeadroomLookM);
        const float h = hit < 0 ? kHeadroomLookM : hit + kAboveM;
        float& best = clear[e][bin];
        best = std::max(best, h);
      }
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
    // Clear heights are kept per tread (the bins one flush merges), the worst tread counting.
    const std::map<int, float>& clear_of = clear[e];
    float tread_clear = 0;
    auto flush_clear = [&] {
      if (area >= 0.05 && (f.headroom_m < 0 || tread_clear < f.headroom_m)) {
        f.headroom_m = tread_clear;
      }
      tread_clear = 0;
    };
    for (const auto& [bin, a] : treads) {
      if (bin > last + 1) {
        if (b.rays != nullptr) flush_clear();
        flush();
      }
      area += a;
      weighted += a * bin * 0.01;
      last = bin;
      if (auto it = clear_of.find(bin); it != clear_of.end()) {
        tread_clear = std::max(tread_clear, it->second);
      }
    }
    if (b.rays != nullptr) flush_clear();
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

}  // namespace

std::pair<std::string, std::string> DiagnoseUnreachable(const ModelBundle& b,
                                                        const UnreachablePart& part,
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
    if (f.headroom_m >= 0 && f.headroom_m < r.height_m()) {
      return {absl::StrFormat("%s %s: %.2f m of headroom over a tread, less than height_m "
                              "%.2f m of robot '%s'",
                              f.label, shape, f.headroom_m, r.height_m(), r.name()),
              "height_m"};
    }
    std::string clear;
    if (f.headroom_m >= kHeadroomLookM) {
      clear = ", open above";
    } else if (f.headroom_m >= 0) {
      clear = absl::StrFormat(", headroom %.2f m", f.headroom_m);
    }
    within.push_back(f.label + " " + shape + clear);
  }
  return {absl::StrFormat(
              "its stairs and ramps (%s) are within the robot's step, slope, width and height "
              "limits (height_m %.2f m), yet the navmesh does not connect them: check their "
              "landings and where they meet the floors",
              absl::StrJoin(within, "; "), r.height_m()),
          ""};
}

}  // namespace covplan::internal
