// Conversions between Eigen vectors and the API's Vec3 message (geometry.proto).
#ifndef COVPLAN_CORE_UTIL_VEC3_PROTO_H_
#define COVPLAN_CORE_UTIL_VEC3_PROTO_H_

#include <Eigen/Core>

#include "covplan/v1/geometry.pb.h"

namespace covplan {

inline void SetVec(v1::Vec3* out, const Eigen::Vector3f& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

inline Eigen::Vector3f ToVector3f(const v1::Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_VEC3_PROTO_H_
