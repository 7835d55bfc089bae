#include "core/plan/robot_exports.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/model/storey_map.h"
#include "core/plan/plan_export.h"
#include "core/util/utf8.h"

namespace covplan {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A name from the model for one line of YAML or CSV: valid UTF-8, no control characters, no
// quotes or backslashes (they would need escaping), at most 200 bytes.
std::string OneLine(const std::string& name) {
  std::string s = ToValidUtf8(name, 200);
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == '"' || c == '\'' || c == '\\') c = ' ';
  }
  return s;
}

}  // namespace

double StopHeadingRad(const v1::Plan& plan, int k) {
  const int n = plan.viewpoints_size();
  if (plan.sensor().horizontal_fov_deg() < 359.9 || n < 2) {
    return plan.viewpoints(k).base_yaw_deg() * kPi / 180.0;
  }
  const auto& a = plan.viewpoints(k < n - 1 ? k : k - 1).base_position();
  const auto& b = plan.viewpoints(k < n - 1 ? k + 1 : k).base_position();
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  if (std::abs(dx) < 1e-9 && std::abs(dy) < 1e-9) return 0;
  return std::atan2(dy, dx);
}

std::vector<std::pair<std::string, std::string>> RobotExportFiles(const ModelBundle& bundle,
                                                                  const PlanResult& result) {
  const v1::Plan& plan = result.plan;
  const Eigen::Vector3d offset = OriginOffset(bundle);  // bundle frame + offset = plan frame
  const std::string frame = plan.frame_id().empty() ? "model" : OneLine(plan.frame_id());
  // At most 4,000 pixels a side: a map stays within 16 MB.
  const double resolution_m = StoreyMapPixelM(bundle, kOccupancyMapResolutionM);
  std::vector<std::pair<std::string, std::string>> files;
  for (size_t s = 0; s < bundle.storeys.size(); ++s) {
    const int storey = static_cast<int>(s);
    const std::string storey_name = OneLine(bundle.storeys[s].name);
    MapFrame f;
    const Image map =
        RenderStoreyMap(bundle, storey, resolution_m, &f, &result.viewpoints.reachable);
    std::string pgm = absl::StrFormat("P5\n# covplan storey %d, frame %s\n%d %d\n255\n", storey,
                                      frame, map.width(), map.height());
    pgm.reserve(pgm.size() + static_cast<size_t>(map.width()) * map.height());
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) {
        const Rgb c = map.Get(x, y);
        const char v = c == kObstacle                                     ? 0
                       : (c == kReachableFloor || c == kUnreachableFloor) ? static_cast<char>(254)
                                                                          : static_cast<char>(205);
        pgm.push_back(v);
      }
    }
    const std::string name = absl::StrFormat("map_storey_%d", storey);
    files.emplace_back(name + ".pgm", std::move(pgm));
    const double origin_x = f.min_x + offset.x();
    const double origin_y = f.max_y - map.height() * f.pixel_m + offset.y();
    files.emplace_back(
        name + ".yaml",
        absl::StrFormat("# ROS map_server map of storey %d '%s' (floor at %.3f m), frame %s\n"
                        "image: %s.pgm\nmode: trinary\nresolution: %.3f\n"
                        "origin: [%.4f, %.4f, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
                        "free_thresh: 0.196\n",
                        storey, storey_name, bundle.storeys[s].height_m + offset.z(), frame, name,
                        f.pixel_m, origin_x, origin_y));
    std::string waypoints = absl::StrFormat(
        "# nav2 waypoints of storey %d '%s' in visiting order (geometry_msgs/PoseStamped)\n"
        "frame_id: %s\nstorey: %d\nwaypoints:\n",
        storey, storey_name, frame, storey);
    int count = 0;
    for (int k = 0; k < plan.viewpoints_size(); ++k) {
      const auto& v = plan.viewpoints(k);
      if (v.storey() != storey) continue;
      const double yaw = StopHeadingRad(plan, k);
      absl::StrAppendFormat(&waypoints,
                            "  - order: %d\n    header: {frame_id: %s}\n    pose:\n"
                            "      position: {x: %.4f, y: %.4f, z: %.4f}\n"
                            "      orientation: {x: 0.0, y: 0.0, z: %.6f, w: %.6f}\n",
                            k + 1, frame, v.base_position().x(), v.base_position().y(),
                            v.base_position().z(), std::sin(yaw / 2), std::cos(yaw / 2));
      ++count;
    }
    if (count == 0) waypoints = waypoints.substr(0, waypoints.size() - 1) + " []\n";
    files.emplace_back(absl::StrFormat("waypoints_storey_%d.yaml", storey), std::move(waypoints));
  }
  std::string csv =
      "order,storey,storey_name,x_m,y_m,z_m,heading_deg,sensor_x_m,sensor_y_m,sensor_z_m,"
      "new_targets,visible_targets,route_distance_m,frame\n";
  for (int k = 0; k < plan.viewpoints_size(); ++k) {
    const auto& v = plan.viewpoints(k);
    std::string storey_name =
        v.storey() >= 0 && v.storey() < static_cast<int>(bundle.storeys.size())
            ? OneLine(bundle.storeys[v.storey()].name)
            : "";
    for (char& ch : storey_name) {
      if (ch == ',') ch = ' ';
    }
    absl::StrAppendFormat(
        &csv, "%d,%d,%s,%.4f,%.4f,%.4f,%.2f,%.4f,%.4f,%.4f,%u,%u,%.3f,%s\n", k + 1, v.storey(),
        storey_name, v.base_position().x(), v.base_position().y(), v.base_position().z(),
        StopHeadingRad(plan, k) * 180.0 / kPi, v.position().x(), v.position().y(), v.position().z(),
        v.reward(), v.visible_target_count(), v.route_distance_m(), frame);
  }
  files.emplace_back("stops.csv", std::move(csv));
  return files;
}

}  // namespace covplan
