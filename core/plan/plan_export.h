// Exports of the planning result: the Plan message (plan.json / viewpoints.json, the contract
// of docs/plan-json.md) and PLY point sets (targets, viewpoints) for MeshLab or
// Blender.
#ifndef COVPLAN_CORE_PLAN_PLAN_EXPORT_H_
#define COVPLAN_CORE_PLAN_PLAN_EXPORT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/model/model_bundle.h"
#include "core/util/vec3_proto.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

// The Plan message without a route: start, sensor, viewpoints, metrics. The viewpoints are the
// selection's stops in `order` (indices into result.selection.chosen) when it is given, else in
// selection order.
// The bundle's origin offset (model frame = internal frame + offset; non-zero for a model far
// from its origin, bundle.proto) as a vector, and the plan's coordinates moved back into the
// model frame: start, viewpoints, route and unreachable parts. Plans are built in the internal
// frame and moved once, at the end.
Eigen::Vector3d OriginOffset(const ModelBundle& bundle);
void ToModelFrame(const ModelBundle& bundle, v1::Plan& plan);

v1::Plan ViewpointsToPlan(const ModelBundle& bundle, const v1::SensorProfile& sensor,
                          const ViewpointResult& result, const Context& ctx,
                          const std::vector<uint32_t>* order = nullptr);

std::string PlanToJson(const v1::Plan& plan);

// Binary little-endian PLY of points with an RGB colour each.
std::string EncodePointsPly(const std::vector<Eigen::Vector3f>& points,
                            const std::vector<std::array<uint8_t, 3>>& colours);
absl::Status WritePointsPly(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                            const std::vector<std::array<uint8_t, 3>>& colours);

// PLY with the route as a polyline (vertices + edges, grey) and a marker vertex per
// viewpoint sensor position (orange), for MeshLab or Blender.
std::string EncodeRoutePly(const v1::Plan& plan);
absl::Status WriteRoutePly(const std::string& path, const v1::Plan& plan);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_EXPORT_H_
