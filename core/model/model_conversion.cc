// ConvertModel (model_bundle.h): the model stage as one function a step, in the order of
// stages::kModelStages. A Conversion carries what the steps hand on: the bundle being built (its
// manifest and stats), the cleaning report, the IFC's navigation-only floors and the offset of a
// model far from its origin.
#include <octomap/OcTree.h>

#include <algorithm>
#include <filesystem>
#include <optional>

#include "absl/strings/str_format.h"
#include "core/model/bim_semantics.h"
#include "core/model/distance_field_builder.h"
#include "core/model/frame_check.h"
#include "core/model/ifc_loader.h"
#include "core/model/mesh_loader.h"
#include "core/model/mesh_transform.h"
#include "core/model/mesh_validate.h"
#include "core/model/model_bundle.h"
#include "core/model/navmesh_builder.h"
#include "core/model/occupancy_builder.h"
#include "core/model/target_orientation.h"
#include "core/model/target_sampler.h"
#include "core/model/target_selection.h"
#include "core/model/voxel_filter.h"
#include "core/util/stages.h"
#include "core/util/vec3_proto.h"

namespace covplan {
namespace {

MeshTransform ToTransform(const v1::MeshTransform& t) {
  MeshTransform m;
  m.scale = t.scale() == 0 ? 1.0 : t.scale();
  m.rotation_deg = {t.rotation_deg().x(), t.rotation_deg().y(), t.rotation_deg().z()};
  m.translation_m = {t.translation_m().x(), t.translation_m().y(), t.translation_m().z()};
  m.up_axis = t.up_axis() == v1::UP_AXIS_Z   ? UpAxis::kZ
              : t.up_axis() == v1::UP_AXIS_Y ? UpAxis::kY
                                             : UpAxis::kAuto;
  return m;
}

// The mesh at `path` in the model frame, less `*offset`: when `*offset` is unset it is found
// here (RecentreFarModel), else applied as given (a target file shares its model's offset).
absl::StatusOr<TriangleMesh> LoadInModelFrame(const std::string& path,
                                              const v1::MeshTransform& transform,
                                              ValidateReport* report,
                                              std::optional<Eigen::Vector3d>* offset) {
  auto mesh = LoadMesh(path);
  if (!mesh.ok()) return mesh.status();
  ApplyTransform(ToTransform(transform).Matrix(path), *mesh);
  if (!offset->has_value()) {
    auto moved = RecentreFarModel(*mesh);
    if (!moved.ok())
      return absl::Status(moved.status().code(),
                          path + ": " + std::string(moved.status().message()));
    *offset = *moved;
  } else if (!(*offset)->isZero()) {
    for (auto& v : mesh->vertices) v = (v.cast<double>() - **offset).cast<float>();
  }
  if (auto s = ValidateAndClean(ValidateOptions(), *mesh, report); !s.ok()) {
    return absl::Status(s.code(), path + ": " + std::string(s.message()));
  }
  return mesh;
}

struct Conversion {
  Conversion(const std::string& model_path, const v1::ConversionParams& raw_params, Context& ctx,
             const ConversionLimits& limits)
      : model_path(model_path),
        raw_params(raw_params),
        params(WithDefaults(raw_params)),
        ctx(ctx),
        limits(limits),
        ifc(IsIfcPath(model_path)) {}

  // The steps, each of one stage (stages.h).
  absl::Status Load();                // kLoad: the mesh in the model frame, cleaned, and its stats
  absl::Status LoadIfcModel();        // (Load of an IFC: web-ifc, then the BIM semantics)
  absl::Status LoadMeshModel();       // (Load of a mesh file: assimp)
  absl::Status DetectStoreyLevels();  // kStoreys
  absl::Status BuildNavigation();     // kNavmesh: the navmesh, the execution layers, per-storey
                                      // walkable area
  absl::Status SelectTargets();       // kTargets: the target surfaces sampled and filtered
  absl::Status BuildOccupancyMap();   // kOccupancy
  absl::Status BuildDistanceFieldAndOrientTargets();  // kDistanceField
  absl::Status BuildRayScene();                       // kRayScene
  void RecordStoreys();  // the storeys into the stats, once their walkable area is known
  void Finish();         // timings, warnings and version into the manifest

  const std::string& model_path;
  const v1::ConversionParams& raw_params;
  const v1::ConversionParams params;  // with the defaults filled in
  Context& ctx;
  const ConversionLimits& limits;
  const bool ifc;
  ModelBundle b;
  v1::BundleManifest& m = b.manifest;
  v1::BundleStats& st = *b.manifest.mutable_stats();
  ValidateReport report;
  // Floors the robot may drive on that are not solid (IfcSpace floors): navmesh input only.
  TriangleMesh nav_only;
  std::optional<Eigen::Vector3d> offset;  // model frame = internal frame + offset
};

absl::Status Conversion::Load() {
  if (auto s = ifc ? LoadIfcModel() : LoadMeshModel(); !s.ok()) return s;
  for (const auto& w : report.warnings) ctx.Warn(w);
  if (limits.max_triangles > 0 && b.mesh.triangles.size() > limits.max_triangles) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the model has %d triangles, more than the limit of %d (--max-triangles); simplify it "
        "or convert a part (one storey, one building) at a time",
        b.mesh.triangles.size(), limits.max_triangles));
  }
  st.set_input_triangle_count(report.input_triangles);
  st.set_triangle_count(b.mesh.triangles.size());
  st.set_vertex_count(b.mesh.vertices.size());
  st.set_merged_vertex_count(report.merged_vertices);
  st.set_removed_degenerate_count(report.removed_degenerate);
  st.set_element_count(b.mesh.element_names.size());
  Eigen::Vector3f lo, hi;
  b.mesh.Bounds(lo, hi);
  SetVec(st.mutable_bbox()->mutable_min(), lo);
  SetVec(st.mutable_bbox()->mutable_max(), hi);
  return absl::OkStatus();
}

absl::Status Conversion::LoadIfcModel() {
  auto loaded = LoadIfc(model_path);
  if (!loaded.ok()) return loaded.status();
  BimGeometry g = ApplyBimSemantics(*loaded, params);
  const Eigen::Affine3d transform = ToTransform(params.transform()).Matrix(model_path);
  ApplyTransform(transform, g.solid);
  if (auto s = ValidateAndClean(ValidateOptions(), g.solid, &report); !s.ok()) {
    return absl::Status(s.code(), model_path + ": " + std::string(s.message()));
  }
  if (!g.space_floors.triangles.empty()) {
    ApplyTransform(transform, g.space_floors);
    ValidateReport ignored;
    if (ValidateAndClean(ValidateOptions(), g.space_floors, &ignored).ok()) {
      nav_only = std::move(g.space_floors);
    }
  }
  b.mesh = std::move(g.solid);
  report.input_triangles = loaded->mesh.triangles.size();  // before the semantics
  const v1::IfcImportHeader& h = loaded->header;
  m.set_ifc_schema(h.schema());
  *m.mutable_elements() = h.elements();
  *m.mutable_ifc_storeys() = h.storeys();
  *m.mutable_origin_offset_m() = h.origin_offset_m();
  // The file's georeference holds for the model frame only when no transform moved it.
  if (h.has_georeference()) {
    if (transform.matrix().isIdentity(1e-12)) {
      *m.mutable_georeference() = h.georeference();
    } else {
      ctx.Warn(
          "the IFC's georeference (IfcSite location, IfcMapConversion) is not used: the "
          "conversion's transform moves the model out of the IFC's frame");
    }
  }
  for (const auto& [cls, n] : g.excluded_triangles_by_class) {
    (*m.mutable_excluded_triangles_by_class())[cls] = n;
  }
  const Eigen::Vector3d o(h.origin_offset_m().x(), h.origin_offset_m().y(),
                          h.origin_offset_m().z());
  offset = o;
  if (o.norm() > 0) {
    ctx.Warn(absl::StrFormat(
        "the model lies far from its origin: it is planned %.0f, %.0f, %.0f m closer to it "
        "(in double precision) and every output is moved back to the IFC's frame",
        o.x(), o.y(), o.z()));
  }
  return absl::OkStatus();
}

absl::Status Conversion::LoadMeshModel() {
  auto mesh = LoadInModelFrame(model_path, params.transform(), &report, &offset);
  if (!mesh.ok()) return mesh.status();
  b.mesh = std::move(*mesh);
  if (!offset->isZero()) {
    m.mutable_origin_offset_m()->set_x(offset->x());
    m.mutable_origin_offset_m()->set_y(offset->y());
    m.mutable_origin_offset_m()->set_z(offset->z());
    ctx.Warn(absl::StrFormat(
        "the model lies far from its origin: it is planned %.0f, %.0f, %.0f m closer to it "
        "and every output is moved back to the model's frame",
        offset->x(), offset->y(), offset->z()));
  }
  if (params.transform().up_axis() == v1::UP_AXIS_AUTO && !FormatIsYUp(model_path)) {
    if (auto w = LikelyWrongUpAxis(b.mesh)) ctx.Warn(*w);
  }
  return absl::OkStatus();
}

absl::Status Conversion::DetectStoreyLevels() {
  StoreyOptions so;
  so.min_area_m2 = params.storey_min_area_m2();
  so.min_separation_m = params.storey_merge_m();
  if (!ifc) {
    b.storeys = DetectStoreys(b.mesh, so);
  } else {
    // Floors of IfcSpaces count, roofs and ceilings do not (bim_semantics.h).
    TriangleMesh floors = WithoutRoofsAndCeilings(b.mesh, m.elements());
    floors.Append(nav_only);
    b.storeys = DetectStoreys(floors, so);
    NameStoreysFromIfc(floors, m.elements(), m.ifc_storeys(), b.storeys);
  }
  // A scale given explicitly (even 1) is taken as the user's word on the unit.
  if (raw_params.transform().scale() == 0) {
    if (auto s = CheckLikelyUnit(b.mesh, b.storeys); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status Conversion::BuildNavigation() {
  NavMeshOptions no;
  const auto& r = params.robot();
  no.agent = {r.radius_m(), r.height_m(), r.max_step_m(), r.max_slope_deg()};
  no.cell_m = params.navmesh_cell_m();
  no.cell_height_m = params.navmesh_cell_height_m();
  no.double_sided_floors = params.double_sided_floors();
  // The bundle mesh first, then the navigation-only floors (walkable wherever they face up).
  if (ifc) no.never_walkable = NeverWalkable(b.mesh, m.elements());
  TriangleMesh with_floors;
  if (!nav_only.triangles.empty()) {
    with_floors = b.mesh;
    with_floors.Append(nav_only);
  }
  const TriangleMesh& nav_input = nav_only.triangles.empty() ? b.mesh : with_floors;
  auto nav = BuildNavMesh(nav_input, no, ctx);
  if (!nav.ok()) return nav.status();
  b.navmesh = std::move(*nav);
  auto layers = NavLayers::Build(nav_input, no, ctx);
  if (!layers.ok()) return layers.status();
  b.nav_layers = *std::move(layers);
  b.nav_floors = nav_only;
  double walkable = 0.0;
  for (const auto& poly : b.navmesh->Polygons()) {
    b.storeys[StoreyOf(b.storeys, poly.centroid.z())].walkable_area_m2 += poly.area_m2;
    walkable += poly.area_m2;
  }
  st.set_walkable_area_m2(walkable);
  st.set_navmesh_tile_count(b.navmesh->tile_count());
  st.set_navmesh_polygon_count(b.navmesh->polygon_count());
  if (walkable == 0.0) {
    ctx.Warn(absl::StrFormat(
        "no floor is traversable for robot '%s' (radius %.2f m, height %.2f m): check the up "
        "axis (--up-axis), the units (--scale) and, for floors wound downwards, "
        "--double-sided-floors",
        r.name(), r.radius_m(), r.height_m()));
  }
  return absl::OkStatus();
}

void Conversion::RecordStoreys() {
  for (size_t i = 0; i < b.storeys.size(); ++i) {
    auto* s = st.add_storeys();
    s->set_index(static_cast<int>(i));
    s->set_height_m(b.storeys[i].height_m);
    s->set_floor_area_m2(b.storeys[i].floor_area_m2);
    s->set_walkable_area_m2(b.storeys[i].walkable_area_m2);
    s->set_name(b.storeys[i].name);
    s->set_global_id(b.storeys[i].global_id);
  }
}

absl::Status Conversion::SelectTargets() {
  TriangleMesh target_mesh;
  const auto& sel = params.target();
  if (!sel.target_file().empty()) {
    ValidateReport target_report;
    auto t = LoadInModelFrame(sel.target_file(), params.transform(), &target_report, &offset);
    if (!t.ok()) return t.status();
    target_mesh = std::move(*t);
  } else {
    TargetCriteria criteria;
    criteria.element_patterns.assign(sel.element_patterns().begin(), sel.element_patterns().end());
    criteria.storeys.assign(sel.storeys().begin(), sel.storeys().end());
    if (ifc) {
      auto mask = BimTargetMask(m.elements(), m.ifc_storeys(), sel, params.furniture_targets());
      if (!mask.ok()) return mask.status();
      criteria.element_mask = std::move(*mask);
    } else {
      if (!sel.ifc_classes().empty() || !sel.global_ids().empty()) {
        return absl::InvalidArgumentError(
            "targets by IFC class or GlobalId need an IFC model; this one is a mesh (select "
            "by element name pattern, storey or box)");
      }
      for (const auto& name : sel.storey_names()) {
        const auto it = std::find_if(b.storeys.begin(), b.storeys.end(),
                                     [&](const StoreyLevel& l) { return l.name == name; });
        if (it == b.storeys.end()) {
          return absl::InvalidArgumentError(absl::StrFormat(
              "target storey '%s' does not exist: the model's storeys are named 'storey 0' to "
              "'storey %d'",
              name, static_cast<int>(b.storeys.size()) - 1));
        }
        criteria.storeys.push_back(static_cast<int>(it - b.storeys.begin()));
      }
    }
    for (const auto& box : sel.boxes()) {  // given in the model frame
      criteria.boxes.emplace_back(
          Eigen::Vector3d(box.min().x(), box.min().y(), box.min().z()) - *offset,
          Eigen::Vector3d(box.max().x(), box.max().y(), box.max().z()) - *offset);
    }
    auto t = SelectTargetMesh(b.mesh, b.storeys, criteria);
    if (!t.ok()) return t.status();
    target_mesh = std::move(*t);
  }
  st.set_target_triangle_count(target_mesh.triangles.size());
  st.set_target_area_m2(target_mesh.total_area());
  // Sampled and filtered as the samples come: only the kept ones are held.
  VoxelFilterStream filter(params.target_leaf_m());
  ForEachSurfaceSample(target_mesh, params.target_samples_per_m2(), params.seed(),
                       [&](const Eigen::Vector3f& p, uint32_t t) { filter.Add(p, t); });
  ctx.Progress(stages::kTargets, 0.8);
  b.targets = MakeTargets(target_mesh, filter.Finish());
  for (auto& t : b.targets) t.storey = StoreyOf(b.storeys, t.position.z());
  b.target_element_names = target_mesh.element_names;
  st.set_target_point_count(b.targets.size());
  if (limits.max_target_points > 0 && b.targets.size() > limits.max_target_points) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the target has %d points, more than the limit of %d (--max-target-points); select "
        "fewer elements or storeys, or a larger --target-leaf",
        b.targets.size(), limits.max_target_points));
  }
  if (b.targets.empty()) {
    Eigen::Vector3f lo, hi;
    b.mesh.Bounds(lo, hi);
    const Eigen::Vector3f size = hi - lo;
    return absl::InvalidArgumentError(absl::StrFormat(
        "the target surfaces have no sample point (target leaf %.3f m): nothing to cover%s",
        params.target_leaf_m(),
        size.maxCoeff() < 1.0f
            ? absl::StrFormat("; the model is %.3f x %.3f x %.3f m, far too small for a "
                              "building: check --scale and the export's units",
                              size.x(), size.y(), size.z())
            : ""));
  }
  return absl::OkStatus();
}

absl::Status Conversion::BuildOccupancyMap() {
  size_t occupied = 0;
  b.occupancy = BuildOccupancy(b.mesh, params.octomap_resolution_m(), ctx, &occupied);
  st.set_occupied_voxel_count(occupied);
  return absl::OkStatus();
}

absl::Status Conversion::BuildDistanceFieldAndOrientTargets() {
  std::vector<Eigen::Vector3f> seeds;
  const float lift = static_cast<float>(0.5 * params.robot().height_m());
  for (const auto& poly : b.navmesh->Polygons()) {
    seeds.push_back(poly.centroid + Eigen::Vector3f(0, 0, lift));
  }
  b.distance_field =
      BuildDistanceField(b.mesh, {params.sdf_voxel_m(), params.sdf_truncation_m()}, seeds, ctx);
  st.set_sdf_voxel_count(b.distance_field.band_voxel_count());
  // Two SDF voxels off the surface: outside the voxels the surface passes through, inside the
  // band (truncation >= 2 voxels is enforced).
  const OrientationCounts oc =
      OrientTargetNormals(b.distance_field, 2 * params.sdf_voxel_m(), b.targets);
  st.set_target_flipped_count(oc.flipped);
  st.set_target_two_sided_count(oc.two_sided);
  return absl::OkStatus();
}

absl::Status Conversion::BuildRayScene() {
  auto rays = RayScene::Build(b.mesh);
  if (!rays.ok()) return rays.status();
  b.rays = std::move(*rays);
  return absl::OkStatus();
}

void Conversion::Finish() {
  for (const auto& [stage, seconds] : ctx.timings()) {
    auto* t = m.add_timings();
    t->set_stage(stage);
    t->set_seconds(seconds);
  }
  for (const auto& w : ctx.warnings()) m.add_warnings(w);
  m.set_covplan_version(COVPLAN_VERSION);
}

}  // namespace

absl::StatusOr<ModelBundle> ConvertModel(const std::string& model_path,
                                         const v1::ConversionParams& params, Context& ctx,
                                         const ConversionLimits& limits) {
  auto digest = DigestConversion(model_path, params);
  if (!digest.ok()) return digest.status();
  return ConvertModel(model_path, *digest, params, ctx, limits);
}

absl::StatusOr<ModelBundle> ConvertModel(const std::string& model_path,
                                         const ConversionDigest& digest,
                                         const v1::ConversionParams& raw_params, Context& ctx,
                                         const ConversionLimits& limits) {
  Conversion c(model_path, raw_params, ctx, limits);
  if (auto s = ValidateConversionParams(c.params); !s.ok()) return s;
  c.m.set_format_version(kBundleFormatVersion);
  c.m.set_source_file(std::filesystem::path(model_path).filename().string());
  *c.m.mutable_params() = c.params;
  c.m.set_key(digest.key);
  c.m.set_mesh_sha256(digest.model_sha256);
  const std::pair<std::string_view, absl::Status (Conversion::*)()> steps[] = {
      {stages::kLoad, &Conversion::Load},
      {stages::kStoreys, &Conversion::DetectStoreyLevels},
      {stages::kNavmesh, &Conversion::BuildNavigation},
      {stages::kTargets, &Conversion::SelectTargets},
      {stages::kOccupancy, &Conversion::BuildOccupancyMap},
      {stages::kDistanceField, &Conversion::BuildDistanceFieldAndOrientTargets},
      {stages::kRayScene, &Conversion::BuildRayScene},
  };
  for (const auto& [stage, step] : steps) {
    {
      ScopedStage scoped(ctx, stage);
      if (auto s = (c.*step)(); !s.ok()) return s;
    }
    if (stage == stages::kNavmesh) c.RecordStoreys();
    if (auto s = ctx.CheckCancelled(stage); !s.ok()) return s;
  }
  c.Finish();
  return std::move(c.b);
}

}  // namespace covplan
