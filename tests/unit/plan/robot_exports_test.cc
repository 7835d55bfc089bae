// The robot-stack exports, read back the way ROS tools read them: the map YAML with yaml-cpp
// (as nav2_map_server does), the PGM by its header, the waypoints as PoseStamped fields. Every
// stop must fall on a free pixel of its storey's map, and every heading be a unit quaternion.
#include "core/plan/robot_exports.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "core/plan/plan_options.h"
#include "tests/support/test_meshes.h"
#include "tests/unit/plan/artificial_plan.h"

namespace covplan {
namespace {

struct Pgm {
  int width = 0, height = 0;
  std::string pixels;
};

// P5 as netpbm defines it: magic, whitespace and comments, width, height, maxval, one byte each.
Pgm ParsePgm(const std::string& bytes) {
  std::istringstream in(bytes);
  std::string magic;
  in >> magic;
  EXPECT_EQ(magic, "P5");
  auto next_number = [&] {
    in >> std::ws;
    while (in.peek() == '#') {
      std::string comment;
      std::getline(in, comment);
      in >> std::ws;
    }
    int v = -1;
    in >> v;
    return v;
  };
  Pgm p;
  p.width = next_number();
  p.height = next_number();
  EXPECT_EQ(next_number(), 255);
  in.get();  // the single whitespace before the raster
  p.pixels.assign(std::istreambuf_iterator<char>(in), {});
  EXPECT_EQ(p.pixels.size(), static_cast<size_t>(p.width) * p.height);
  return p;
}

TEST(RobotExports, MapsAndWaypointsLoadAsRosToolsReadThem) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  const PlanResult* plan = &testing_util::ArtificialPlan();
  ASSERT_GT(plan->plan.viewpoints_size(), 0);
  std::map<std::string, std::string> files;
  for (auto& [name, bytes] : RobotExportFiles(bundle, *plan)) files[name] = bytes;
  ASSERT_TRUE(files.count("map_storey_0.yaml") && files.count("map_storey_0.pgm") &&
              files.count("waypoints_storey_0.yaml") && files.count("stops.csv"));

  const YAML::Node map = YAML::Load(files["map_storey_0.yaml"]);
  EXPECT_EQ(map["image"].as<std::string>(), "map_storey_0.pgm");
  EXPECT_EQ(map["mode"].as<std::string>(), "trinary");
  const double resolution = map["resolution"].as<double>();
  EXPECT_DOUBLE_EQ(resolution, kOccupancyMapResolutionM);
  const auto origin = map["origin"].as<std::vector<double>>();
  ASSERT_EQ(origin.size(), 3u);
  EXPECT_EQ(map["negate"].as<int>(), 0);
  EXPECT_GT(map["occupied_thresh"].as<double>(), map["free_thresh"].as<double>());

  const Pgm pgm = ParsePgm(files["map_storey_0.pgm"]);
  std::set<unsigned char> values(pgm.pixels.begin(), pgm.pixels.end());
  for (unsigned char v : values) EXPECT_TRUE(v == 0 || v == 205 || v == 254) << int{v};
  EXPECT_TRUE(values.count(0) && values.count(254)) << "walls and free floor";

  const YAML::Node wp = YAML::Load(files["waypoints_storey_0.yaml"]);
  const std::string frame = wp["frame_id"].as<std::string>();
  EXPECT_EQ(frame, plan->plan.frame_id());
  ASSERT_EQ(static_cast<int>(wp["waypoints"].size()), plan->plan.viewpoints_size());
  int order = 0;
  for (const YAML::Node& w : wp["waypoints"]) {
    EXPECT_EQ(w["order"].as<int>(), ++order) << "visiting order";
    EXPECT_EQ(w["header"]["frame_id"].as<std::string>(), frame);
    const double x = w["pose"]["position"]["x"].as<double>();
    const double y = w["pose"]["position"]["y"].as<double>();
    const YAML::Node q = w["pose"]["orientation"];
    const double z = q["z"].as<double>(), qw = q["w"].as<double>();
    EXPECT_NEAR(q["x"].as<double>() * q["x"].as<double>() +
                    q["y"].as<double>() * q["y"].as<double>() + z * z + qw * qw,
                1.0, 1e-6);
    // map_server's convention: origin is the lower-left pixel's corner; rows run top down.
    const int px = static_cast<int>(std::floor((x - origin[0]) / resolution));
    const int row = pgm.height - 1 - static_cast<int>(std::floor((y - origin[1]) / resolution));
    ASSERT_TRUE(px >= 0 && px < pgm.width && row >= 0 && row < pgm.height) << x << ", " << y;
    EXPECT_EQ(static_cast<unsigned char>(pgm.pixels[static_cast<size_t>(row) * pgm.width + px]),
              254)
        << "stop " << order << " stands on free floor";
  }
  // A 360-degree sensor's stop faces the next stop.
  if (plan->plan.viewpoints_size() >= 2) {
    const auto& a = plan->plan.viewpoints(0).base_position();
    const auto& b = plan->plan.viewpoints(1).base_position();
    EXPECT_NEAR(StopHeadingRad(plan->plan, 0), std::atan2(b.y() - a.y(), b.x() - a.x()), 1e-9);
  }
  // stops.csv: a header and a row per stop, 14 columns each.
  std::istringstream csv(files["stops.csv"]);
  std::string line;
  int rows = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 13) << line;
    ++rows;
  }
  EXPECT_EQ(rows, plan->plan.viewpoints_size() + 1);
}

struct Pose {
  double x, y, z, yaw;
};
std::vector<Pose> Waypoints(const std::string& yaml, std::string* frame) {
  const YAML::Node wp = YAML::Load(yaml);
  *frame = wp["frame_id"].as<std::string>();
  std::vector<Pose> out;
  for (const YAML::Node& w : wp["waypoints"]) {
    const YAML::Node p = w["pose"]["position"], q = w["pose"]["orientation"];
    out.push_back({p["x"].as<double>(), p["y"].as<double>(), p["z"].as<double>(),
                   2 * std::atan2(q["z"].as<double>(), q["w"].as<double>())});
  }
  return out;
}

// The map's value at a point of its frame, as map_server places pixels; -1 outside.
int MapValue(const std::string& yaml, const Pgm& pgm, double x, double y) {
  const YAML::Node map = YAML::Load(yaml);
  const double r = map["resolution"].as<double>();
  const auto origin = map["origin"].as<std::vector<double>>();
  const int px = static_cast<int>(std::floor((x - origin[0]) / r));
  const int row = pgm.height - 1 - static_cast<int>(std::floor((y - origin[1]) / r));
  if (px < 0 || px >= pgm.width || row < 0 || row >= pgm.height) return -1;
  return static_cast<unsigned char>(pgm.pixels[static_cast<size_t>(row) * pgm.width + px]);
}

TEST(RobotExports, MapAlignmentPutsEveryRobotExportInTheRobotsFrame) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  const PlanResult& plan = testing_util::ArtificialPlan();
  ASSERT_GT(plan.plan.viewpoints_size(), 1);
  PlanResult aligned = plan;
  v1::MapAlignment* a = aligned.plan.mutable_request()->mutable_map_alignment();
  a->set_frame_id("site/map");
  a->mutable_translation()->set_x(12.5);
  a->mutable_translation()->set_y(-3);
  a->mutable_translation()->set_z(0.25);
  a->set_yaw_deg(30);
  const double yaw = 30 * M_PI / 180, c = std::cos(yaw), s = std::sin(yaw);
  auto to_map = [&](double x, double y) {
    return std::pair<double, double>{c * x - s * y + 12.5, s * x + c * y - 3};
  };
  std::map<std::string, std::string> model, robot;
  for (auto& [name, bytes] : RobotExportFiles(bundle, plan)) model[name] = bytes;
  for (auto& [name, bytes] : RobotExportFiles(bundle, aligned)) robot[name] = bytes;

  // Waypoints: R p + t, headings turned by the yaw, in the map's frame.
  std::string model_frame, robot_frame;
  const auto before = Waypoints(model["waypoints_storey_0.yaml"], &model_frame);
  const auto after = Waypoints(robot["waypoints_storey_0.yaml"], &robot_frame);
  EXPECT_EQ(robot_frame, "site/map");
  ASSERT_EQ(before.size(), after.size());
  const Pgm pgm = ParsePgm(robot["map_storey_0.pgm"]);
  for (size_t k = 0; k < before.size(); ++k) {
    const auto [x, y] = to_map(before[k].x, before[k].y);
    EXPECT_NEAR(after[k].x, x, 1e-3);
    EXPECT_NEAR(after[k].y, y, 1e-3);
    EXPECT_NEAR(after[k].z, before[k].z + 0.25, 1e-3);
    EXPECT_NEAR(std::remainder(after[k].yaw - before[k].yaw - yaw, 2 * M_PI), 0, 1e-5);
    // The turned map has free floor under every stop.
    EXPECT_EQ(MapValue(robot["map_storey_0.yaml"], pgm, after[k].x, after[k].y), 254)
        << "stop " << k + 1;
  }
  // The turned map keeps the walls where they are in the robot's frame: the model map's wall
  // pixels, moved, land on wall pixels (nearest-pixel resampling: all but a few at corners).
  const Pgm flat = ParsePgm(model["map_storey_0.pgm"]);
  const YAML::Node flat_map = YAML::Load(model["map_storey_0.yaml"]);
  const double r = flat_map["resolution"].as<double>();
  const auto origin = flat_map["origin"].as<std::vector<double>>();
  int walls = 0, kept = 0;
  for (int row = 0; row < flat.height; row += 3) {
    for (int col = 0; col < flat.width; col += 3) {
      if (flat.pixels[static_cast<size_t>(row) * flat.width + col] != 0) continue;
      const double x = origin[0] + (col + 0.5) * r, y = origin[1] + (flat.height - row - 0.5) * r;
      const auto [mx, my] = to_map(x, y);
      ++walls;
      kept += MapValue(robot["map_storey_0.yaml"], pgm, mx, my) == 0;
    }
  }
  ASSERT_GT(walls, 100);
  EXPECT_GT(kept, 0.9 * walls) << kept << " of " << walls;
  // stops.csv names the map's frame.
  EXPECT_NE(robot["stops.csv"].find(",site/map\n"), std::string::npos);
  EXPECT_EQ(robot["stops.csv"].find("," + model_frame + "\n"), std::string::npos);

  // A frame name that is not one is refused before planning.
  v1::PlanOptions o;
  o.mutable_map_alignment()->set_frame_id("map; rm -rf");
  EXPECT_EQ(ToPlanRequest(o, bundle).status().code(), absl::StatusCode::kInvalidArgument);
  o.mutable_map_alignment()->set_frame_id("map");
  o.mutable_map_alignment()->set_yaw_deg(std::nan(""));
  EXPECT_EQ(ToPlanRequest(o, bundle).status().code(), absl::StatusCode::kInvalidArgument);
  o.mutable_map_alignment()->set_yaw_deg(90);
  auto request = ToPlanRequest(o, bundle);
  ASSERT_TRUE(request.ok()) << request.status();
  ASSERT_TRUE(request->map_alignment.has_value());
  EXPECT_EQ(request->map_alignment->frame_id(), "map");
}

}  // namespace
}  // namespace covplan
