#include "core/model/model_bundle.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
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
#include "core/model/navmesh_builder.h"
#include "core/model/occupancy_builder.h"
#include "core/model/profile_loader.h"
#include "core/model/target_orientation.h"
#include "core/model/target_sampler.h"
#include "core/model/target_selection.h"
#include "core/model/voxel_filter.h"
#include "core/util/sha256.h"
#include "core/util/stages.h"
#include "core/util/vec3_proto.h"

namespace covplan {

ModelBundle::ModelBundle() = default;
ModelBundle::~ModelBundle() = default;
ModelBundle::ModelBundle(ModelBundle&&) noexcept = default;
ModelBundle& ModelBundle::operator=(ModelBundle&&) noexcept = default;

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

}  // namespace

v1::ConversionParams WithDefaults(v1::ConversionParams p) {
#define COVPLAN_DEFAULT(msg, field, value) \
  if ((msg).field() == 0) (msg).set_##field(value)
  COVPLAN_DEFAULT(*p.mutable_transform(), scale, 1.0);
  COVPLAN_DEFAULT(p, target_leaf_m, 0.1);  // paper §IV
  // Enough samples that almost every surface voxel receives one: ~4 per leaf² of surface leaves
  // a voxel empty with probability e^-4 (2 %), and only where a surface barely grazes it.
  COVPLAN_DEFAULT(p, target_samples_per_m2, 4.0 / (p.target_leaf_m() * p.target_leaf_m()));
  COVPLAN_DEFAULT(p, octomap_resolution_m, 0.075);  // paper §IV
  COVPLAN_DEFAULT(p, sdf_voxel_m, 0.05);            // paper §IV (real model)
  COVPLAN_DEFAULT(p, sdf_truncation_m, 3 * p.sdf_voxel_m());
  COVPLAN_DEFAULT(p, navmesh_cell_m, 0.05);
  COVPLAN_DEFAULT(p, navmesh_cell_height_m, 0.02);
  COVPLAN_DEFAULT(p, storey_min_area_m2, 4.0);
  COVPLAN_DEFAULT(p, storey_merge_m, 1.8);
#undef COVPLAN_DEFAULT
  return p;
}

absl::Status ValidateConversionParams(const v1::ConversionParams& p) {
  auto bad = [](double v) { return !std::isfinite(v) || v <= 0; };
  if (bad(p.transform().scale()) || bad(p.target_samples_per_m2()) || bad(p.target_leaf_m()) ||
      bad(p.octomap_resolution_m()) || bad(p.sdf_voxel_m()) || bad(p.sdf_truncation_m()) ||
      bad(p.navmesh_cell_m()) || bad(p.navmesh_cell_height_m())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "conversion parameters must be finite and > 0: scale %g, target density %g /m², leaf "
        "%g m, octomap %g m, sdf voxel %g m, sdf truncation %g m, navmesh cell %g/%g m",
        p.transform().scale(), p.target_samples_per_m2(), p.target_leaf_m(),
        p.octomap_resolution_m(), p.sdf_voxel_m(), p.sdf_truncation_m(), p.navmesh_cell_m(),
        p.navmesh_cell_height_m()));
  }
  if (p.sdf_truncation_m() < 2 * p.sdf_voxel_m()) {
    return absl::InvalidArgumentError(
        "sdf truncation must be at least two SDF voxels (gradients need both neighbours)");
  }
  for (const auto* v : {&p.transform().rotation_deg(), &p.transform().translation_m()}) {
    if (!std::isfinite(v->x()) || !std::isfinite(v->y()) || !std::isfinite(v->z())) {
      return absl::InvalidArgumentError("the mesh transform has a non-finite value");
    }
  }
  return ValidateRobotProfile(p.robot());
}

absl::StatusOr<std::string> BundleKey(const std::string& model_path,
                                      const v1::ConversionParams& params) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model_path, ec)) {
    return absl::NotFoundError("model file not found: " + model_path);
  }
  if (const auto& t = params.target().target_file();
      !t.empty() && !std::filesystem::is_regular_file(t, ec)) {
    return absl::NotFoundError("target file not found: " + t);
  }
  auto mesh_sha = Sha256File(model_path);
  if (!mesh_sha.ok()) return mesh_sha.status();
  v1::ConversionParams canonical = WithDefaults(params);
  std::string target_sha;
  if (!canonical.target().target_file().empty()) {
    auto sha = Sha256File(canonical.target().target_file());
    if (!sha.ok()) return sha.status();
    target_sha = *sha;
    canonical.mutable_target()->clear_target_file();
  }
  canonical.mutable_robot()->clear_description();
  // An empty selection and an unset one mean the same (the complete model).
  if (canonical.target().ByteSizeLong() == 0) canonical.clear_target();
  std::string bytes;
  google::protobuf::io::StringOutputStream stream(&bytes);
  {
    google::protobuf::io::CodedOutputStream out(&stream);
    out.SetSerializationDeterministic(true);
    canonical.SerializeToCodedStream(&out);
  }
  Sha256 h;
  h.Update(absl::StrFormat("covplan-bundle-v%d-r%d\n", kBundleFormatVersion, kModelStageRevision));
  h.Update(*mesh_sha);
  h.Update("\n");
  h.Update(target_sha);
  h.Update("\n");
  h.Update(bytes);
  return h.HexDigest();
}

absl::StatusOr<ModelBundle> ConvertModel(const std::string& model_path,
                                         const v1::ConversionParams& raw_params, Context& ctx,
                                         const ConversionLimits& limits) {
  const v1::ConversionParams params = WithDefaults(raw_params);
  if (auto s = ValidateConversionParams(params); !s.ok()) return s;
  ModelBundle b;
  v1::BundleManifest& m = b.manifest;
  v1::BundleStats& st = *m.mutable_stats();
  m.set_format_version(kBundleFormatVersion);
  m.set_source_file(std::filesystem::path(model_path).filename().string());
  *m.mutable_params() = params;
  {
    auto key = BundleKey(model_path, params);
    if (!key.ok()) return key.status();
    m.set_key(*key);
    auto sha = Sha256File(model_path);
    if (!sha.ok()) return sha.status();
    m.set_mesh_sha256(*sha);
  }

  ValidateReport report;
  // Floors the robot may drive on that are not solid (IfcSpace floors): navmesh input only.
  TriangleMesh nav_only;
  const bool ifc = IsIfcPath(model_path);
  std::optional<Eigen::Vector3d> offset;  // model frame = internal frame + offset
  {
    ScopedStage stage(ctx, stages::kLoad);
    if (ifc) {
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
    } else {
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
    }
  }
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
  if (auto s = ctx.CheckCancelled(stages::kLoad); !s.ok()) return s;

  {
    ScopedStage stage(ctx, stages::kStoreys);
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
  }

  {
    ScopedStage stage(ctx, stages::kNavmesh);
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
  }
  for (size_t i = 0; i < b.storeys.size(); ++i) {
    auto* s = st.add_storeys();
    s->set_index(static_cast<int>(i));
    s->set_height_m(b.storeys[i].height_m);
    s->set_floor_area_m2(b.storeys[i].floor_area_m2);
    s->set_walkable_area_m2(b.storeys[i].walkable_area_m2);
    s->set_name(b.storeys[i].name);
    s->set_global_id(b.storeys[i].global_id);
  }
  if (auto s = ctx.CheckCancelled(stages::kNavmesh); !s.ok()) return s;

  {
    ScopedStage stage(ctx, stages::kTargets);
    TriangleMesh target_mesh;
    const auto& sel = params.target();
    if (!sel.target_file().empty()) {
      ValidateReport target_report;
      auto t = LoadInModelFrame(sel.target_file(), params.transform(), &target_report, &offset);
      if (!t.ok()) return t.status();
      target_mesh = std::move(*t);
    } else {
      TargetCriteria criteria;
      criteria.element_patterns.assign(sel.element_patterns().begin(),
                                       sel.element_patterns().end());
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
    const SurfaceSamples samples =
        SampleSurface(target_mesh, params.target_samples_per_m2(), params.seed());
    ctx.Progress(stages::kTargets, 0.5);
    b.targets =
        MakeTargets(target_mesh, samples, VoxelFilter(samples.positions, params.target_leaf_m()));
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
  }
  if (auto s = ctx.CheckCancelled(stages::kTargets); !s.ok()) return s;

  {
    ScopedStage stage(ctx, stages::kOccupancy);
    size_t occupied = 0;
    b.occupancy = BuildOccupancy(b.mesh, params.octomap_resolution_m(), ctx, &occupied);
    st.set_occupied_voxel_count(occupied);
  }
  if (auto s = ctx.CheckCancelled(stages::kOccupancy); !s.ok()) return s;

  {
    ScopedStage stage(ctx, stages::kDistanceField);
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
  }
  if (auto s = ctx.CheckCancelled(stages::kDistanceField); !s.ok()) return s;

  {
    ScopedStage stage(ctx, stages::kRayScene);
    auto rays = RayScene::Build(b.mesh);
    if (!rays.ok()) return rays.status();
    b.rays = std::move(*rays);
  }

  for (const auto& [stage, seconds] : ctx.timings()) {
    auto* t = m.add_timings();
    t->set_stage(stage);
    t->set_seconds(seconds);
  }
  for (const auto& w : ctx.warnings()) m.add_warnings(w);
  m.set_covplan_version(COVPLAN_VERSION);
  return b;
}

absl::StatusOr<std::shared_ptr<const NavLayers>> ExecutionLayers(const ModelBundle& bundle,
                                                                 Context& ctx) {
  if (bundle.nav_layers) return bundle.nav_layers;
  if (!bundle.navmesh) return absl::FailedPreconditionError("the bundle has no navmesh");
  const auto& params = bundle.manifest.params();
  NavMeshOptions no;
  no.agent = bundle.navmesh->agent();
  no.cell_m = params.navmesh_cell_m();
  no.cell_height_m = params.navmesh_cell_height_m();
  no.double_sided_floors = params.double_sided_floors();
  if (bundle.nav_floors.triangles.empty()) return NavLayers::Build(bundle.mesh, no, ctx);
  TriangleMesh mesh = bundle.mesh;
  mesh.Append(bundle.nav_floors);
  return NavLayers::Build(mesh, no, ctx);
}

}  // namespace covplan
