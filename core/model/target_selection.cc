#include "core/model/target_selection.h"

#include <re2/re2.h>

#include <algorithm>
#include <memory>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace covplan {

absl::StatusOr<TriangleMesh> SelectTargetMesh(const TriangleMesh& mesh,
                                              const std::vector<StoreyLevel>& storeys,
                                              const TargetCriteria& criteria) {
  if (criteria.empty()) return mesh;
  // RE2: matching time is linear in the name whatever the pattern (a user's `^(a+)+$` cannot
  // hold a converter); no backreferences or lookaround, which RE2 refuses with its reason.
  std::vector<std::unique_ptr<re2::RE2>> patterns;
  for (const auto& p : criteria.element_patterns) {
    re2::RE2::Options options;
    options.set_log_errors(false);
    options.set_max_mem(int64_t{8} << 20);
    auto re = std::make_unique<re2::RE2>(p, options);
    if (!re->ok()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("bad target element pattern '%s': %s", p, re->error()));
    }
    patterns.push_back(std::move(re));
  }
  for (int s : criteria.storeys) {
    if (s < 0 || s >= static_cast<int>(storeys.size())) {
      return absl::InvalidArgumentError(
          absl::StrFormat("target storey %d does not exist: the model has %d storeys (0..%d)", s,
                          storeys.size(), static_cast<int>(storeys.size()) - 1));
    }
  }
  std::vector<char> element_ok(mesh.element_names.size(), patterns.empty());
  for (size_t e = 0; e < mesh.element_names.size() && !patterns.empty(); ++e) {
    element_ok[e] = std::any_of(patterns.begin(), patterns.end(), [&](const auto& r) {
      return re2::RE2::FullMatch(mesh.element_names[e], *r);
    });
  }
  if (!criteria.element_mask.empty()) {
    if (criteria.element_mask.size() != element_ok.size()) {
      return absl::InvalidArgumentError("the target element mask does not fit the model");
    }
    for (size_t e = 0; e < element_ok.size(); ++e) element_ok[e] &= criteria.element_mask[e];
  }
  TriangleMesh out;
  out.vertices = mesh.vertices;
  out.element_names = mesh.element_names;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!element_ok[mesh.triangle_element[t]]) continue;
    const Eigen::Vector3d c = mesh.centroid(t).cast<double>();
    if (!criteria.storeys.empty()) {
      const int s = StoreyOf(storeys, c.z());
      if (std::find(criteria.storeys.begin(), criteria.storeys.end(), s) ==
          criteria.storeys.end()) {
        continue;
      }
    }
    if (!criteria.boxes.empty() &&
        std::none_of(criteria.boxes.begin(), criteria.boxes.end(),
                     [&](const Eigen::AlignedBox3d& b) { return b.contains(c); })) {
      continue;
    }
    out.triangles.push_back(mesh.triangles[t]);
    out.triangle_element.push_back(mesh.triangle_element[t]);
  }
  if (out.triangles.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the target selection matches no triangle (patterns [%s], %d storeys, %d boxes; the "
        "model has %d elements, e.g. '%s')",
        absl::StrJoin(criteria.element_patterns, ", "), criteria.storeys.size(),
        criteria.boxes.size(), mesh.element_names.size(),
        mesh.element_names.empty() ? "" : mesh.element_names.front()));
  }
  return out;
}

}  // namespace covplan
