// Selects the target part of the complete model (paper §III-A: "a subset of the complete
// model ... e.g. only single rooms"): triangles whose element name matches any of the
// patterns (RE2 syntax, whole-name match), whose storey is listed, whose centroid lies in
// any of the boxes, and whose element the mask allows. An empty criterion matches everything;
// criteria combine with AND.
#ifndef COVPLAN_CORE_MODEL_TARGET_SELECTION_H_
#define COVPLAN_CORE_MODEL_TARGET_SELECTION_H_

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/storey_detector.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

struct TargetCriteria {
  std::vector<std::string> element_patterns;
  std::vector<int> storeys;
  std::vector<Eigen::AlignedBox3d> boxes;
  // Per element name of the mesh (when not empty): 0 = never a target (BimTargetMask's IFC
  // criteria and the furniture rule).
  std::vector<char> element_mask;
  bool empty() const {
    return element_patterns.empty() && storeys.empty() && boxes.empty() && element_mask.empty();
  }
};

// The selected sub-mesh; InvalidArgument for a bad regex or an empty selection (naming the
// criteria and how many elements exist).
absl::StatusOr<TriangleMesh> SelectTargetMesh(const TriangleMesh& mesh,
                                              const std::vector<StoreyLevel>& storeys,
                                              const TargetCriteria& criteria);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TARGET_SELECTION_H_
