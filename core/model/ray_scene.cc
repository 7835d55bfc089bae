#include "core/model/ray_scene.h"

#include <embree3/rtcore.h>

#include <limits>
#include <vector>

namespace covplan {

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

RayScene::~RayScene() = default;

absl::StatusOr<std::unique_ptr<RayScene>> RayScene::Build(const TriangleMesh& mesh) {
  std::unique_ptr<RayScene> rs(new RayScene());
  rs->impl_ = std::make_unique<Impl>();
  Impl& m = *rs->impl_;
  m.device = rtcNewDevice(nullptr);  // no "threads=N": with TBB tasking it caps the process
  if (m.device == nullptr) return absl::InternalError("embree: cannot create a device");
  m.scene = rtcNewScene(m.device);
  RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree-owned buffers are padded for its SIMD loads; our vectors are not.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             mesh.triangles.size()));
  if (v == nullptr || idx == nullptr) {
    rtcReleaseGeometry(geom);
    return absl::ResourceExhaustedError("embree: cannot allocate geometry buffers");
  }
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    v[3 * i] = mesh.vertices[i].x();
    v[3 * i + 1] = mesh.vertices[i].y();
    v[3 * i + 2] = mesh.vertices[i].z();
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) idx[3 * t + k] = mesh.triangles[t][k];
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(m.scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(m.scene);
  if (rtcGetDeviceError(m.device) != RTC_ERROR_NONE) {
    return absl::InternalError("embree: scene build failed");
  }
  return rs;
}

bool RayScene::Occluded(const Eigen::Vector3f& from, const Eigen::Vector3f& to,
                        float end_epsilon_m) const {
  const Eigen::Vector3f d = to - from;
  const float length = d.norm();
  if (length <= end_epsilon_m) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray{};
  ray.org_x = from.x();
  ray.org_y = from.y();
  ray.org_z = from.z();
  ray.dir_x = d.x() / length;
  ray.dir_y = d.y() / length;
  ray.dir_z = d.z() / length;
  ray.tnear = 0.0f;
  ray.tfar = length - end_epsilon_m;
  ray.mask = 0xFFFFFFFFu;
  ray.flags = 0;
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
}

void RayScene::OccludedFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* targets,
                            size_t count, float end_epsilon_m, uint8_t* occluded) const {
  thread_local std::vector<RTCRay> rays;
  rays.resize(count);
  std::vector<uint8_t> skip(count, 0);
  for (size_t i = 0; i < count; ++i) {
    const Eigen::Vector3f d = targets[i] - origin;
    const float length = d.norm();
    RTCRay& ray = rays[i];
    ray.org_x = origin.x();
    ray.org_y = origin.y();
    ray.org_z = origin.z();
    ray.tnear = 0.0f;
    ray.mask = 0xFFFFFFFFu;
    ray.flags = 0;
    ray.time = 0.0f;
    ray.id = static_cast<unsigned>(i);
    if (length <= end_epsilon_m) {  // too short to be blocked: an empty ray
      ray.dir_x = 1.0f;
      ray.dir_y = ray.dir_z = 0.0f;
      ray.tfar = 0.0f;
      skip[i] = 1;
      continue;
    }
    ray.dir_x = d.x() / length;
    ray.dir_y = d.y() / length;
    ray.dir_z = d.z() / length;
    ray.tfar = length - end_epsilon_m;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded1M(impl_->scene, &context, rays.data(), static_cast<unsigned>(count), sizeof(RTCRay));
  for (size_t i = 0; i < count; ++i) occluded[i] = !skip[i] && rays[i].tfar < 0.0f;
}

float RayScene::FirstHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                         float max_distance_m, unsigned* triangle) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = direction.x();
  rh.ray.dir_y = direction.y();
  rh.ray.dir_z = direction.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = max_distance_m;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return -1.0f;
  if (triangle != nullptr) *triangle = rh.hit.primID;
  return rh.ray.tfar;
}

}  // namespace covplan
