#include "core/model/bim_semantics.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/model/internal/convex_cut.h"

namespace covplan {
namespace {

enum class Role { kSolid, kSpace, kExcluded };

bool IsFurniture(const std::string& ifc_class) {
  return IfcClassMatches(ifc_class, "IfcFurnishingElement") ||
         IfcClassMatches(ifc_class, "IfcFurniture") ||
         IfcClassMatches(ifc_class, "IfcSystemFurnitureElement");
}

Role RoleOf(const v1::BimElement& e, const v1::ConversionParams& params) {
  const std::string& c = e.ifc_class();
  if (IfcClassMatches(c, "IfcSpace")) return Role::kSpace;
  for (const char* never : {"IfcOpeningElement", "IfcOpeningStandardCase", "IfcVirtualElement",
                            "IfcAnnotation", "IfcGrid"}) {
    if (IfcClassMatches(c, never)) return Role::kExcluded;
  }
  if (IfcClassMatches(c, "IfcSite") && !params.site_terrain()) return Role::kExcluded;
  if (IfcClassMatches(c, "IfcDoor") && params.doors() == v1::DOORS_OPEN) return Role::kExcluded;
  return Role::kSolid;
}

bool IsRoof(const v1::BimElement& e) {
  const std::string type = absl::AsciiStrToUpper(e.predefined_type());
  return IfcClassMatches(e.ifc_class(), "IfcRoof") ||
         (IfcClassMatches(e.ifc_class(), "IfcSlab") && type == "ROOF") ||
         (IfcClassMatches(e.ifc_class(), "IfcCovering") && type == "ROOFING");
}

bool IsStairOrRampPart(const v1::BimElement& e) {
  return IsStairOrRamp(e.ifc_class()) || (IfcClassMatches(e.ifc_class(), "IfcSlab") &&
                                          absl::AsciiStrToUpper(e.predefined_type()) == "LANDING");
}

// One stair or ramp: the x-y hull of its flights and landings and its height range.
struct Stairwell {
  internal::Polygon2d hull;
  Eigen::AlignedBox2d box;
  double bottom_z = 0.0, top_z = 0.0;
};

// Flights and landings whose footprints come within kJoinM of each other and whose heights
// meet (within kJoinM) are one stair; a stair must rise at least kMinRiseM.
std::vector<Stairwell> FindStairwells(const IfcModel& model) {
  constexpr double kJoinM = 0.5, kMinRiseM = 0.3;
  const TriangleMesh& in = model.mesh;
  const int ne = model.header.elements_size();
  std::vector<Eigen::AlignedBox3d> box(ne);
  std::vector<std::vector<Eigen::Vector2d>> points(ne);
  for (size_t t = 0; t < in.triangles.size(); ++t) {
    const uint32_t e = in.triangle_element[t];
    if (!IsStairOrRampPart(model.header.elements(e))) continue;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = in.corner(t, k).cast<double>();
      box[e].extend(p);
      points[e].push_back(p.head<2>());
    }
  }
  std::vector<int> parts;
  for (int e = 0; e < ne; ++e) {
    if (!box[e].isEmpty()) parts.push_back(e);
  }
  // Union-find over the parts (a building has tens of them, so pairs are cheap).
  std::vector<int> parent(parts.size());
  for (size_t i = 0; i < parts.size(); ++i) parent[i] = static_cast<int>(i);
  const auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (size_t i = 0; i < parts.size(); ++i) {
    for (size_t j = i + 1; j < parts.size(); ++j) {
      Eigen::AlignedBox3d a = box[parts[i]];
      a.min().array() -= kJoinM;
      a.max().array() += kJoinM;
      if (a.intersects(box[parts[j]]))
        parent[find(static_cast<int>(i))] = find(static_cast<int>(j));
    }
  }
  std::map<int, std::vector<int>> groups;
  for (size_t i = 0; i < parts.size(); ++i) groups[find(static_cast<int>(i))].push_back(parts[i]);
  std::vector<Stairwell> wells;
  for (const auto& [root, members] : groups) {
    std::vector<Eigen::Vector2d> all;
    Eigen::AlignedBox3d b;
    for (int e : members) {
      all.insert(all.end(), points[e].begin(), points[e].end());
      b.extend(box[e]);
    }
    if (b.max().z() - b.min().z() < kMinRiseM) continue;
    Stairwell w;
    w.hull = internal::ConvexHull(all);
    if (w.hull.size() < 3) continue;
    for (const auto& p : w.hull) w.box.extend(p);
    w.bottom_z = b.min().z();
    w.top_z = b.max().z();
    wells.push_back(std::move(w));
  }
  return wells;
}

// A space on the storey a stair arrives at spans its well, so its floor would be a lid over
// the flights (no headroom under it) and a floor over the void: space floors higher than
// kAboveFootM over a stair's foot and at most kAboveHeadM over its head are cut open over
// the stair's hull. The floors at its foot and on the storeys above stay.
void CutStairwells(const std::vector<Stairwell>& wells, TriangleMesh& floors) {
  constexpr double kAboveFootM = 0.5, kAboveHeadM = 0.5;
  for (const Stairwell& w : wells) {
    std::vector<std::array<uint32_t, 3>> kept;
    std::vector<uint32_t> kept_element;
    for (size_t t = 0; t < floors.triangles.size(); ++t) {
      const auto& tri = floors.triangles[t];
      const uint32_t e = floors.triangle_element[t];
      const Eigen::Vector3d p0 = floors.vertices[tri[0]].cast<double>();
      const Eigen::Vector3d p1 = floors.vertices[tri[1]].cast<double>();
      const Eigen::Vector3d p2 = floors.vertices[tri[2]].cast<double>();
      const double z = (p0.z() + p1.z() + p2.z()) / 3.0;
      Eigen::AlignedBox2d tb(p0.head<2>());
      tb.extend(p1.head<2>());
      tb.extend(p2.head<2>());
      const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
      if (z <= w.bottom_z + kAboveFootM || z > w.top_z + kAboveHeadM || !tb.intersects(w.box) ||
          n.z() <= 0) {
        kept.push_back(tri);
        kept_element.push_back(e);
        continue;
      }
      // Heights of the pieces' corners from the triangle's plane.
      const auto height = [&](const Eigen::Vector2d& q) {
        return p0.z() - (n.x() * (q.x() - p0.x()) + n.y() * (q.y() - p0.y())) / n.z();
      };
      for (const auto& piece :
           internal::SubtractConvex({p0.head<2>(), p1.head<2>(), p2.head<2>()}, w.hull)) {
        const auto base = static_cast<uint32_t>(floors.vertices.size());
        for (const auto& q : piece) {
          floors.vertices.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()),
                                       static_cast<float>(height(q)));
        }
        for (uint32_t k = 1; k + 1 < piece.size(); ++k) {
          kept.push_back({base, base + k, base + k + 1});
          kept_element.push_back(e);
        }
      }
    }
    floors.triangles = std::move(kept);
    floors.triangle_element = std::move(kept_element);
  }
}

bool IsCeiling(const v1::BimElement& e) {
  return IfcClassMatches(e.ifc_class(), "IfcCovering") &&
         absl::AsciiStrToUpper(e.predefined_type()) == "CEILING";
}

}  // namespace

bool IfcClassMatches(const std::string& ifc_class, const std::string& query) {
  const std::string c = absl::AsciiStrToLower(ifc_class), q = absl::AsciiStrToLower(query);
  return c == q || c == q + "standardcase" || c == q + "elementedcase";
}

bool IsStairOrRamp(const std::string& ifc_class) {
  return IfcClassMatches(ifc_class, "IfcStair") || IfcClassMatches(ifc_class, "IfcStairFlight") ||
         IfcClassMatches(ifc_class, "IfcRamp") || IfcClassMatches(ifc_class, "IfcRampFlight");
}

BimGeometry ApplyBimSemantics(const IfcModel& model, const v1::ConversionParams& params) {
  const TriangleMesh& in = model.mesh;
  std::vector<Role> roles;
  roles.reserve(model.header.elements_size());
  for (const auto& e : model.header.elements()) roles.push_back(RoleOf(e, params));
  // A storey with slabs of its own (floor or roof) has its floors modelled: its spaces' floors
  // would only add floor where there is none (the roof storey's spaces, a shaft).
  std::vector<char> storey_has_slabs(model.header.storeys_size() + 1, 0);
  for (const auto& e : model.header.elements()) {
    const bool slab = IsRoof(e) || (IfcClassMatches(e.ifc_class(), "IfcSlab") &&
                                    absl::AsciiStrToUpper(e.predefined_type()) != "LANDING");
    if (slab && e.storey() >= 0) storey_has_slabs[e.storey()] = 1;
  }
  BimGeometry g;
  for (TriangleMesh* m : {&g.solid, &g.space_floors}) {
    m->vertices = in.vertices;
    m->element_names = in.element_names;
  }
  for (size_t t = 0; t < in.triangles.size(); ++t) {
    const uint32_t e = in.triangle_element[t];
    switch (roles[e]) {
      case Role::kSolid:
        g.solid.triangles.push_back(in.triangles[t]);
        g.solid.triangle_element.push_back(e);
        break;
      case Role::kSpace: {
        // A space is a closed volume: its floor is the faces whose outward normal points down.
        const Eigen::Vector3d n = in.area_normal(t).cast<double>();
        const double len = n.norm();
        const int storey = model.header.elements(e).storey();
        if (len > 0 && n.z() / len < -0.9 && (storey < 0 || !storey_has_slabs[storey])) {
          const auto& tri = in.triangles[t];
          g.space_floors.triangles.push_back({tri[0], tri[2], tri[1]});
          g.space_floors.triangle_element.push_back(e);
        }
        ++g.excluded_triangles_by_class[model.header.elements(e).ifc_class()];
        break;
      }
      case Role::kExcluded:
        ++g.excluded_triangles_by_class[model.header.elements(e).ifc_class()];
        break;
    }
  }
  CutStairwells(FindStairwells(model), g.space_floors);
  // An open door's threshold: the floor of its opening, which the spaces on either side do not
  // cover (they end at the wall faces). The door's footprint at its lowest point, facing up.
  if (params.doors() == v1::DOORS_OPEN) {
    std::vector<Eigen::AlignedBox3f> door_boxes(model.header.elements_size());
    for (size_t t = 0; t < in.triangles.size(); ++t) {
      const uint32_t e = in.triangle_element[t];
      if (!IfcClassMatches(model.header.elements(e).ifc_class(), "IfcDoor")) continue;
      for (int k = 0; k < 3; ++k) door_boxes[e].extend(in.corner(t, k));
    }
    for (size_t e = 0; e < door_boxes.size(); ++e) {
      const Eigen::AlignedBox3f& box = door_boxes[e];
      if (box.isEmpty()) continue;
      const float z = box.min().z();
      const auto base = static_cast<uint32_t>(g.space_floors.vertices.size());
      g.space_floors.vertices.emplace_back(box.min().x(), box.min().y(), z);
      g.space_floors.vertices.emplace_back(box.max().x(), box.min().y(), z);
      g.space_floors.vertices.emplace_back(box.max().x(), box.max().y(), z);
      g.space_floors.vertices.emplace_back(box.min().x(), box.max().y(), z);
      g.space_floors.triangles.push_back({base, base + 1, base + 2});
      g.space_floors.triangles.push_back({base, base + 2, base + 3});
      g.space_floors.triangle_element.insert(g.space_floors.triangle_element.end(), 2,
                                             static_cast<uint32_t>(e));
    }
  }
  return g;
}

absl::StatusOr<std::vector<char>> BimTargetMask(
    const google::protobuf::RepeatedPtrField<v1::BimElement>& elements,
    const google::protobuf::RepeatedPtrField<v1::IfcStorey>& storeys,
    const v1::TargetSelection& selection, bool furniture_targets) {
  std::set<std::string> classes_present;
  for (const auto& e : elements) classes_present.insert(e.ifc_class());
  for (const auto& q : selection.ifc_classes()) {
    if (std::none_of(classes_present.begin(), classes_present.end(),
                     [&](const std::string& c) { return IfcClassMatches(c, q); })) {
      return absl::InvalidArgumentError(
          absl::StrFormat("target class '%s' is not in the model (its classes: %s)", q,
                          absl::StrJoin(classes_present, ", ")));
    }
  }
  std::unordered_map<std::string, int> element_by_guid;
  for (int i = 0; i < elements.size(); ++i) element_by_guid.emplace(elements[i].global_id(), i);
  std::vector<std::string> unknown;
  for (const auto& id : selection.global_ids()) {
    if (!element_by_guid.contains(id)) unknown.push_back(id);
  }
  if (!unknown.empty()) {
    const size_t unknown_count = unknown.size();
    if (unknown.size() > 5) unknown.resize(5);
    return absl::InvalidArgumentError(absl::StrFormat(
        "%d of the %d target GlobalIds are not elements with geometry in the model (e.g. %s)",
        unknown_count, selection.global_ids_size(), absl::StrJoin(unknown, ", ")));
  }
  std::vector<char> storey_ok(storeys.size(), selection.storey_names().empty());
  for (const auto& name : selection.storey_names()) {
    bool found = false;
    for (int s = 0; s < storeys.size(); ++s) {
      if (absl::EqualsIgnoreCase(storeys[s].name(), name)) storey_ok[s] = found = true;
    }
    if (!found) {
      std::vector<std::string> names;
      for (const auto& s : storeys) names.push_back("'" + s.name() + "'");
      return absl::InvalidArgumentError(absl::StrFormat(
          "target storey '%s' is not an IfcBuildingStorey of the model (its storeys: %s)", name,
          absl::StrJoin(names, ", ")));
    }
  }
  const std::unordered_set<std::string> guids(selection.global_ids().begin(),
                                              selection.global_ids().end());
  std::vector<char> ok(elements.size(), 1);
  for (int i = 0; i < elements.size(); ++i) {
    const v1::BimElement& e = elements[i];
    if (!selection.ifc_classes().empty() &&
        std::none_of(selection.ifc_classes().begin(), selection.ifc_classes().end(),
                     [&](const std::string& q) { return IfcClassMatches(e.ifc_class(), q); })) {
      ok[i] = 0;
    }
    if (!guids.empty() && !guids.contains(e.global_id())) ok[i] = 0;
    if (!selection.storey_names().empty() && (e.storey() < 0 || !storey_ok[e.storey()])) ok[i] = 0;
    // Furniture is left out by default, not when the user asked for it by class or GlobalId.
    const bool asked = !selection.ifc_classes().empty() || !guids.empty();
    if (IsFurniture(e.ifc_class()) && !furniture_targets && !asked) ok[i] = 0;
  }
  return ok;
}

std::vector<char> NeverWalkable(
    const TriangleMesh& mesh, const google::protobuf::RepeatedPtrField<v1::BimElement>& elements) {
  std::vector<char> never(mesh.triangles.size(), 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const uint32_t e = mesh.triangle_element[t];
    never[t] = e < static_cast<uint32_t>(elements.size()) && IsCeiling(elements[e]);
  }
  return never;
}

TriangleMesh WithoutRoofsAndCeilings(
    const TriangleMesh& mesh, const google::protobuf::RepeatedPtrField<v1::BimElement>& elements) {
  TriangleMesh out;
  out.vertices = mesh.vertices;
  out.element_names = mesh.element_names;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const uint32_t e = mesh.triangle_element[t];
    if (e < static_cast<uint32_t>(elements.size()) &&
        (IsRoof(elements[e]) || IsCeiling(elements[e]))) {
      continue;
    }
    out.triangles.push_back(mesh.triangles[t]);
    out.triangle_element.push_back(e);
  }
  return out;
}

void NameStoreysFromIfc(const TriangleMesh& mesh,
                        const google::protobuf::RepeatedPtrField<v1::BimElement>& elements,
                        const google::protobuf::RepeatedPtrField<v1::IfcStorey>& storeys,
                        std::vector<StoreyLevel>& levels, double tolerance_m) {
  if (levels.empty() || storeys.empty()) return;
  // Upward-facing area near each level, by containing storey and by roof / not roof.
  const size_t n = levels.size();
  std::vector<std::vector<double>> by_storey(n, std::vector<double>(storeys.size() + 1, 0.0));
  std::vector<double> roof(n, 0.0), total(n, 0.0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d an = mesh.area_normal(t).cast<double>();
    const double len = an.norm();
    if (len <= 0.0 || an.z() / len < 0.9) continue;
    const double z = mesh.centroid(t).z();
    size_t best = n;
    double best_d = tolerance_m;
    for (size_t l = 0; l < n; ++l) {
      const double d = std::abs(levels[l].height_m - z);
      if (d <= best_d) best = l, best_d = d;
    }
    if (best == n) continue;
    const uint32_t e = mesh.triangle_element[t];
    if (e >= static_cast<uint32_t>(elements.size())) continue;
    const double area = 0.5 * len;
    const int s = elements[e].storey();
    by_storey[best][s < 0 ? storeys.size() : static_cast<size_t>(s)] += area;
    total[best] += area;
    if (IsRoof(elements[e])) roof[best] += area;
  }
  std::vector<StoreyLevel> kept;
  std::unordered_map<std::string, int> uses;
  for (size_t l = 0; l < n; ++l) {
    // A roof is not a storey, but the lowest level always stays (there must be one).
    if (total[l] > 0 && roof[l] > 0.5 * total[l] && !(kept.empty() && l + 1 == n)) continue;
    StoreyLevel level = levels[l];
    const auto& areas = by_storey[l];
    const size_t s = std::max_element(areas.begin(), areas.end() - 1) - areas.begin();
    if (areas[s] > 0) {
      level.global_id = storeys[s].global_id();
      level.name = storeys[s].name().empty() ? level.name : storeys[s].name();
    }
    kept.push_back(std::move(level));
  }
  for (size_t i = 0; i < kept.size(); ++i) {
    if (kept[i].global_id.empty()) kept[i].name = "storey " + std::to_string(i);
    const int k = ++uses[kept[i].name];
    if (k > 1) kept[i].name += " (" + std::to_string(k) + ")";
  }
  levels = std::move(kept);
}

}  // namespace covplan
