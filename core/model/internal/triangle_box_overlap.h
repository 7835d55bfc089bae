// Exact triangle / axis-aligned box overlap by the separating axis theorem: 3 box axes, the
// triangle normal and the 9 edge-axis cross products (Akenine-Möller, "Fast 3D Triangle-Box
// Overlap Testing", JGT 2001).
#ifndef COVPLAN_CORE_MODEL_INTERNAL_TRIANGLE_BOX_OVERLAP_H_
#define COVPLAN_CORE_MODEL_INTERNAL_TRIANGLE_BOX_OVERLAP_H_

#include <Eigen/Geometry>

namespace covplan::internal {

bool TriangleBoxOverlap(const Eigen::Vector3d& box_center, const Eigen::Vector3d& half_size,
                        const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_TRIANGLE_BOX_OVERLAP_H_
