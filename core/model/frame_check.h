// Checks of the model's frame before the costly stages, so a model in the wrong frame fails in
// a second with the option that fixes it instead of grinding for minutes or crashing:
//   - far from its origin (map coordinates): the mesh is moved near the origin and the offset
//     kept, so every output returns to the model's frame; refused where the file's own float32
//     coordinates are already coarser than kMaxSpacing_m there (assimp reads meshes in float32);
//   - a likely wrong unit (centimetres or millimetres read as metres): refused unless the scale
//     was given explicitly;
//   - a likely wrong up axis (a Y-up file read as Z-up): a warning naming --up-axis.
// Thread safety: pure functions.
#ifndef COVPLAN_CORE_MODEL_FRAME_CHECK_H_
#define COVPLAN_CORE_MODEL_FRAME_CHECK_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/storey_detector.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

inline constexpr double kFarFromOrigin_m = 2000.0;  // float32 spacing there: 0.12 mm
inline constexpr double kMaxSpacing_m = 0.05;       // float32 spacing at 4.2e5 m

// Moves a mesh whose coordinates reach beyond kFarFromOrigin_m near the origin (whole metres of
// its bounding box centre, per axis that is far) and returns that offset (zero when nothing
// moved). InvalidArgument when the float32 coordinates are spaced more than kMaxSpacing_m apart
// where the model lies.
absl::StatusOr<Eigen::Vector3d> RecentreFarModel(TriangleMesh& mesh);

// InvalidArgument when the model is over 100 m tall with fewer floor levels than one per 20 m:
// centimetres or millimetres read as metres (the message names --scale).
absl::Status CheckLikelyUnit(const TriangleMesh& mesh, const std::vector<StoreyLevel>& storeys);

// A warning when the model is much deeper along z than along y and thinnest along y: a Y-up
// file read as Z-up (the message names --up-axis y).
std::optional<std::string> LikelyWrongUpAxis(const TriangleMesh& mesh);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_FRAME_CHECK_H_
