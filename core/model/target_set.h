// The target set (paper §III-A): points on the surfaces that must be seen, each with the
// normal of its triangle (for the back-face test) and the element and storey it belongs to.
#ifndef COVPLAN_CORE_MODEL_TARGET_SET_H_
#define COVPLAN_CORE_MODEL_TARGET_SET_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace covplan {

struct TargetPoint {
  Eigen::Vector3f position;
  Eigen::Vector3f normal;  // unit, toward free space; zero = free on both sides (two-sided)
  uint32_t element = 0;    // index into the target mesh's element names
  int32_t storey = 0;
  uint32_t triangle = 0;  // triangle of the target mesh the point lies on
};

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TARGET_SET_H_
