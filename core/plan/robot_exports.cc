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

constexpr char kFree = static_cast<char>(254);
constexpr char kUnknown = static_cast<char>(205);

// An occupancy grid in ROS map_server's layout: row 0 at the top, `origin` the lower-left
// corner of the lower-left pixel.
struct Grid {
  int width = 0, height = 0;
  double origin_x = 0, origin_y = 0, pixel_m = 0.05;
  std::string cells;
};

// The grid in the map's frame: shifted, or for a yaw, resampled (nearest pixel) onto a grid
// of the same pixel size aligned with the map's axes; what it does not cover is unknown.
Grid Resample(const Grid& in, const MapTransform& m) {
  Grid out;
  out.pixel_m = in.pixel_m;
  if (std::abs(m.s) < 1e-12 && m.c > 0) {
    out = in;
    out.origin_x += m.t.x();
    out.origin_y += m.t.y();
    return out;
  }
  const double w_m = in.width * in.pixel_m, h_m = in.height * in.pixel_m;
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  for (double dx : {0.0, w_m}) {
    for (double dy : {0.0, h_m}) {
      const double x = in.origin_x + dx, y = in.origin_y + dy;
      const double mx = m.c * x - m.s * y + m.t.x(), my = m.s * x + m.c * y + m.t.y();
      lo_x = std::min(lo_x, mx);
      hi_x = std::max(hi_x, mx);
      lo_y = std::min(lo_y, my);
      hi_y = std::max(hi_y, my);
    }
  }
  out.width = static_cast<int>(std::ceil((hi_x - lo_x) / in.pixel_m - 1e-9));
  out.height = static_cast<int>(std::ceil((hi_y - lo_y) / in.pixel_m - 1e-9));
  out.origin_x = lo_x;
  out.origin_y = lo_y;
  out.cells.assign(static_cast<size_t>(out.width) * out.height, kUnknown);
  for (int row = 0; row < out.height; ++row) {
    const double my = lo_y + (out.height - row - 0.5) * in.pixel_m - m.t.y();
    for (int col = 0; col < out.width; ++col) {
      const double mx = lo_x + (col + 0.5) * in.pixel_m - m.t.x();
      // Back to the plan frame: R^T (m - t).
      const double x = m.c * mx + m.s * my, y = -m.s * mx + m.c * my;
      const double i = std::floor((x - in.origin_x) / in.pixel_m);
      const double j = std::floor((in.origin_y + h_m - y) / in.pixel_m);  // row from the top
      if (i < 0 || j < 0 || i >= in.width || j >= in.height) continue;
      out.cells[static_cast<size_t>(row) * out.width + col] =
          in.cells[static_cast<size_t>(j) * in.width + static_cast<size_t>(i)];
    }
  }
  return out;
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

MapTransform::MapTransform(const v1::Plan& plan) {
  if (plan.request().has_map_alignment()) {
    const v1::MapAlignment& a = plan.request().map_alignment();
    aligned = true;
    frame = OneLine(a.frame_id());
    t = {a.translation().x(), a.translation().y(), a.translation().z()};
    yaw = a.yaw_deg() * kPi / 180.0;
  } else {
    frame = plan.frame_id().empty() ? "model" : OneLine(plan.frame_id());
  }
  c = std::cos(yaw);
  s = std::sin(yaw);
}

Eigen::Vector3d MapTransform::Apply(const v1::Vec3& p) const {
  return {c * p.x() - s * p.y() + t.x(), s * p.x() + c * p.y() + t.y(), p.z() + t.z()};
}

double MapTransform::Heading(double rad) const {
  return yaw == 0 ? rad : std::remainder(rad + yaw, 2 * kPi);
}

std::vector<std::pair<std::string, std::string>> RobotExportFiles(const ModelBundle& bundle,
                                                                  const PlanResult& result) {
  const v1::Plan& plan = result.plan;
  const Eigen::Vector3d offset = OriginOffset(bundle);  // bundle frame + offset = plan frame
  const MapTransform to_map(plan);
  const std::string& frame = to_map.frame;
  // At most 4,000 pixels a side: a map stays within 16 MB (turned by 45 degrees onto a robot
  // map's axes, 5,657 a side and 32 MB).
  const double resolution_m = StoreyMapPixelM(bundle, kOccupancyMapResolutionM);
  std::vector<std::pair<std::string, std::string>> files;
  for (size_t s = 0; s < bundle.storeys.size(); ++s) {
    const int storey = static_cast<int>(s);
    const std::string storey_name = OneLine(bundle.storeys[s].name);
    MapFrame f;
    const Image map =
        RenderStoreyMap(bundle, storey, resolution_m, &f, &result.viewpoints.reachable);
    Grid grid;
    grid.width = map.width();
    grid.height = map.height();
    grid.cells.reserve(static_cast<size_t>(map.width()) * map.height());
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) {
        const Rgb c = map.Get(x, y);
        grid.cells.push_back(c == kObstacle                                     ? 0
                             : (c == kReachableFloor || c == kUnreachableFloor) ? kFree
                                                                                : kUnknown);
      }
    }
    // The plan frame's lower-left corner, then the map in the robot's frame.
    grid.origin_x = f.min_x + offset.x();
    grid.origin_y = f.max_y - map.height() * f.pixel_m + offset.y();
    grid.pixel_m = f.pixel_m;
    grid = Resample(grid, to_map);
    std::string pgm = absl::StrFormat("P5\n# covplan storey %d, frame %s\n%d %d\n255\n", storey,
                                      frame, grid.width, grid.height);
    pgm.append(grid.cells.begin(), grid.cells.end());
    const std::string name = absl::StrFormat("map_storey_%d", storey);
    files.emplace_back(name + ".pgm", std::move(pgm));
    files.emplace_back(
        name + ".yaml",
        absl::StrFormat("# ROS map_server map of storey %d '%s' (floor at %.3f m), frame %s\n"
                        "image: %s.pgm\nmode: trinary\nresolution: %.3f\n"
                        "origin: [%.4f, %.4f, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
                        "free_thresh: 0.196\n",
                        storey, storey_name, bundle.storeys[s].height_m + offset.z() + to_map.t.z(),
                        frame, name, grid.pixel_m, grid.origin_x, grid.origin_y));
    std::string waypoints = absl::StrFormat(
        "# nav2 waypoints of storey %d '%s' in visiting order (geometry_msgs/PoseStamped)\n"
        "frame_id: %s\nstorey: %d\nwaypoints:\n",
        storey, storey_name, frame, storey);
    int count = 0;
    for (int k = 0; k < plan.viewpoints_size(); ++k) {
      const auto& v = plan.viewpoints(k);
      if (v.storey() != storey) continue;
      const double yaw = to_map.Heading(StopHeadingRad(plan, k));
      const Eigen::Vector3d p = to_map.Apply(v.base_position());
      absl::StrAppendFormat(&waypoints,
                            "  - order: %d\n    header: {frame_id: %s}\n    pose:\n"
                            "      position: {x: %.4f, y: %.4f, z: %.4f}\n"
                            "      orientation: {x: 0.0, y: 0.0, z: %.6f, w: %.6f}\n",
                            k + 1, frame, p.x(), p.y(), p.z(), std::sin(yaw / 2),
                            std::cos(yaw / 2));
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
    const Eigen::Vector3d base = to_map.Apply(v.base_position());
    const Eigen::Vector3d sensor = to_map.Apply(v.position());
    absl::StrAppendFormat(&csv, "%d,%d,%s,%.4f,%.4f,%.4f,%.2f,%.4f,%.4f,%.4f,%u,%u,%.3f,%s\n",
                          k + 1, v.storey(), storey_name, base.x(), base.y(), base.z(),
                          to_map.Heading(StopHeadingRad(plan, k)) * 180.0 / kPi, sensor.x(),
                          sensor.y(), sensor.z(), v.reward(), v.visible_target_count(),
                          v.route_distance_m(), frame);
  }
  files.emplace_back("stops.csv", std::move(csv));
  return files;
}

}  // namespace covplan
