#include "core/model/frame_check.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace covplan {

absl::StatusOr<Eigen::Vector3d> RecentreFarModel(TriangleMesh& mesh) {
  Eigen::Vector3f lo, hi;
  mesh.Bounds(lo, hi);
  const double far = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  if (far <= kFarFromOrigin_m) return Eigen::Vector3d::Zero();
  // Spacing of float32 values at the largest coordinate: 2^(exponent - 23).
  const double spacing = std::ldexp(1.0, std::ilogb(far) - 23);
  if (spacing > kMaxSpacing_m) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the model lies %.3g m from its origin, where its file's 32-bit coordinates are %.2g m "
        "apart: too coarse to plan on. Export it in local coordinates (near 0, 0, 0, e.g. "
        "relative to the project base point), or give the IFC, which is read in double "
        "precision",
        far, spacing));
  }
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    if (std::max(std::abs(lo[a]), std::abs(hi[a])) > kFarFromOrigin_m) {
      offset[a] = std::round(0.5 * (static_cast<double>(lo[a]) + hi[a]));
    }
  }
  for (auto& v : mesh.vertices) v = (v.cast<double>() - offset).cast<float>();
  return offset;
}

absl::Status CheckLikelyUnit(const TriangleMesh& mesh, const std::vector<StoreyLevel>& storeys) {
  Eigen::Vector3f lo, hi;
  mesh.Bounds(lo, hi);
  const double height = hi.z() - lo.z();
  const size_t levels = std::max<size_t>(storeys.size(), 1);
  // Too small for any building a robot drives in: no side reaches a metre.
  const double largest = (hi - lo).cast<double>().maxCoeff();
  if (largest < 1.0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the model is %.3f x %.3f x %.3f m: far too small for a building; if its unit is not "
        "the metre, give --scale (1000 for kilometres, or the factor it was scaled down by); if "
        "it is in metres, pass --scale 1",
        hi.x() - lo.x(), hi.y() - lo.y(), height));
  }
  if (height <= 100.0 || height / levels <= 20.0) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrFormat(
      "the model is %.0f m tall with %d floor level%s (one every %.0f m) and %.0f x %.0f m wide: "
      "it looks like centimetres (--scale 0.01) or millimetres (--scale 0.001) read as metres; "
      "if it is in metres, pass --scale 1",
      height, levels, levels == 1 ? "" : "s", height / levels, hi.x() - lo.x(), hi.y() - lo.y()));
}

std::optional<std::string> LikelyWrongUpAxis(const TriangleMesh& mesh) {
  Eigen::Vector3f lo, hi;
  mesh.Bounds(lo, hi);
  const Eigen::Vector3f size = hi - lo;
  if (size.y() < size.x() && size.y() < size.z() && size.z() > 2.0f * size.y()) {
    return absl::StrFormat(
        "the model is %.1f m along y but %.1f m along z (up): if y is its up axis (most glTF, "
        "OBJ and FBX exports from Y-up tools), convert with --up-axis y",
        size.y(), size.z());
  }
  return std::nullopt;
}

}  // namespace covplan
