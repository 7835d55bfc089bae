// Exports of a plan that robot stacks load, all in the robot map's frame when the request has a
// MapAlignment (plan.request.map_alignment: a point p of the plan's frame is R_z(yaw) p + t
// there, a heading turns by the yaw, and the occupancy maps are resampled onto the map's axes),
// else in the plan's frame (Plan.frame_id); metres, z up, headings counter-clockwise from +x:
//
// - map_storey_N.pgm + map_storey_N.yaml: the storey's occupancy map in ROS map_server's format
//   (0.05 m per pixel, coarser where a side would pass 4,000 pixels, up to 5,657 once turned onto
//   a robot map's axes; trinary: 254 free floor, 0
//   obstacle 0.3-1.6 m above the floor, 205 unknown; `origin` is the lower-left pixel's corner, yaw
//   0; thresholds as ROS map_saver writes them).
// - waypoints_storey_N.yaml: the storey's stops in visiting order as nav2 poses
//   (geometry_msgs/PoseStamped fields: header.frame_id, pose.position, pose.orientation) for
//   nav2's waypoint follower, each with its order in the whole plan.
// - stops.csv: every stop, one row each.
//
// A stop's heading: the sensor's yaw for a sensor that sees less than the full circle; for a
// 360-degree sensor, whose yaw does not matter, the direction of travel to the next stop (from
// the previous one for the last), so the robot does not turn on the spot.
#ifndef COVPLAN_CORE_PLAN_ROBOT_EXPORTS_H_
#define COVPLAN_CORE_PLAN_ROBOT_EXPORTS_H_

#include <string>
#include <utility>
#include <vector>

#include "core/model/model_bundle.h"
#include "core/plan/plan_builder.h"

namespace covplan {

inline constexpr double kOccupancyMapResolutionM = 0.05;

// The heading of stop k (radians).
double StopHeadingRad(const v1::Plan& plan, int k);

// The plan frame -> robot map transform of the plan's request (MapAlignment), or the identity
// in the plan's own frame (Plan.frame_id, "model" when empty) when the request names none.
struct MapTransform {
  explicit MapTransform(const v1::Plan& plan);
  Eigen::Vector3d Apply(const v1::Vec3& p) const;  // R_z(yaw) p + t
  double Heading(double rad) const;                // turned by the yaw

  bool aligned = false;  // the request names a robot map
  std::string frame;     // one line of valid UTF-8 without quotes: safe in YAML and CSV
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double yaw = 0, c = 1, s = 0;  // radians, cos, sin
};

// (file name, bytes) for every file above.
std::vector<std::pair<std::string, std::string>> RobotExportFiles(const ModelBundle& bundle,
                                                                  const PlanResult& plan);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_ROBOT_EXPORTS_H_
