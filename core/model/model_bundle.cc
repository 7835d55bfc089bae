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
  auto digest = DigestConversion(model_path, params);
  if (!digest.ok()) return digest.status();
  return digest->key;
}

absl::StatusOr<ConversionDigest> DigestConversion(const std::string& model_path,
                                                  const v1::ConversionParams& params,
                                                  const std::string& model_sha256) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model_path, ec)) {
    return absl::NotFoundError("model file not found: " + model_path);
  }
  if (const auto& t = params.target().target_file();
      !t.empty() && !std::filesystem::is_regular_file(t, ec)) {
    return absl::NotFoundError("target file not found: " + t);
  }
  absl::StatusOr<std::string> mesh_sha = model_sha256;
  if (model_sha256.empty()) mesh_sha = Sha256File(model_path);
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
  return ConversionDigest{.model_sha256 = *mesh_sha, .key = h.HexDigest()};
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
