// The model stage (paper §III-A, "process prior information"), stated whole:
//
//   model file --LoadMesh--> TriangleMesh (file frame, per-triangle element names)
//     --ApplyTransform (scale, rotation, translation, up axis)--> model frame, Z up, metres
//     --ValidateAndClean (NaN, empty, extent; weld, drop degenerate)--> complete model
//     --DetectStoreys--> floor levels
//     --BuildNavMesh (robot radius/height/step/slope)--> NavMesh, walkable area per storey
//        and NavLayers::Build--> the same floor as tile-cache layers (execution replanning)
//     --SelectTargetMesh | target file--> target mesh
//        --SampleSurface (seeded) --VoxelFilter (0.1 m)--> TargetPoints (+ normal, element, storey)
//     --BuildOccupancy (triangle-box voxelisation)--> OctoMap OcTree (0.075 m)
//     --BuildDistanceField (narrow band, flood-fill sign)--> DistanceField (0.05 m)
//        --OrientTargetNormals--> target normals toward free space (or two-sided)
//     --RayScene::Build--> Embree BVH
//
// A ModelBundle is keyed by sha256(mesh bytes, target bytes, canonical conversion parameters)
// and stored on disk by bundle_store.h; every planning job of the model reuses it.
#ifndef COVPLAN_CORE_MODEL_MODEL_BUNDLE_H_
#define COVPLAN_CORE_MODEL_MODEL_BUNDLE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/distance_field.h"
#include "core/model/nav_layers.h"
#include "core/model/navmesh.h"
#include "core/model/ray_scene.h"
#include "core/model/storey_detector.h"
#include "core/model/target_set.h"
#include "core/model/triangle_mesh.h"
#include "core/util/context.h"
#include "covplan/v1/bundle.pb.h"

namespace octomap {
class OcTree;
}

namespace covplan {

inline constexpr uint32_t kBundleFormatVersion = 3;
// Bumped when the model stage makes another bundle from the same file and parameters (the BIM
// semantics, the pinned web-ifc): part of the bundle key, so bundles cached by an older
// covplan are converted again instead of reused.
inline constexpr uint32_t kModelStageRevision = 5;

struct ModelBundle {
  ModelBundle();
  ~ModelBundle();
  ModelBundle(ModelBundle&&) noexcept;
  ModelBundle& operator=(ModelBundle&&) noexcept;

  v1::BundleManifest manifest;
  TriangleMesh mesh;  // the complete model
  // Floors only the navmesh walks on (IfcSpace floors of IFC models without slabs; empty for
  // others): navmesh input = mesh + nav_floors.
  TriangleMesh nav_floors;
  std::vector<std::string> target_element_names;
  std::vector<StoreyLevel> storeys;
  std::vector<TargetPoint> targets;
  std::unique_ptr<octomap::OcTree> occupancy;
  DistanceField distance_field;
  std::unique_ptr<NavMesh> navmesh;
  // The same floor, for execution replanning; null in bundles of covplan before model-stage
  // revision 4 (ExecutionLayers makes it then).
  std::shared_ptr<const NavLayers> nav_layers;
  std::unique_ptr<RayScene> rays;  // rebuilt from `mesh` on load, not stored
};

// Paper defaults for every unset (zero) field; the robot must already be set.
v1::ConversionParams WithDefaults(v1::ConversionParams params);

// Checks parameter ranges (positive resolutions, finite transform, valid robot).
absl::Status ValidateConversionParams(const v1::ConversionParams& params);

// The cache key of a conversion: sha256 over the mesh's sha256, the target file's sha256 (or
// nothing) and the deterministic serialisation of the parameters (with defaults filled in, and
// without the target file's path, so the same bytes converted from two paths share a key).
absl::StatusOr<std::string> BundleKey(const std::string& model_path,
                                      const v1::ConversionParams& params);

// A conversion's names, from one read of the model file: its sha256 and the BundleKey. A caller
// that hashed the file already (the server, while receiving it) passes its hex sha256, and the
// file is not read.
struct ConversionDigest {
  std::string model_sha256;
  std::string key;
};
absl::StatusOr<ConversionDigest> DigestConversion(const std::string& model_path,
                                                  const v1::ConversionParams& params,
                                                  const std::string& model_sha256 = "");

// Size limits of a conversion (0: none), checked as soon as the number is known, so an
// oversized model fails fast (ResourceExhausted) instead of filling memory. Not part of the
// bundle key: a limit decides whether a bundle is made, not what it holds.
struct ConversionLimits {
  uint64_t max_triangles = 0;      // after loading and cleaning
  uint64_t max_target_points = 0;  // after sampling and the voxel filter
};

// The bundle's execution layers, or for an older bundle without them, layers built now from
// its mesh and navigation floors (what that bundle's navmesh was built from, less the IFC
// never-walkable marks).
absl::StatusOr<std::shared_ptr<const NavLayers>> ExecutionLayers(const ModelBundle& bundle,
                                                                 Context& ctx);

// Runs the whole model stage. Progress goes to ctx, stage names as in the summary.
// (model_conversion.cc)
absl::StatusOr<ModelBundle> ConvertModel(const std::string& model_path,
                                         const v1::ConversionParams& params, Context& ctx,
                                         const ConversionLimits& limits = {});
// The same with the digest of these arguments computed by the caller (DigestConversion), so the
// file is not read again for it.
absl::StatusOr<ModelBundle> ConvertModel(const std::string& model_path,
                                         const ConversionDigest& digest,
                                         const v1::ConversionParams& params, Context& ctx,
                                         const ConversionLimits& limits = {});

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_MODEL_BUNDLE_H_
