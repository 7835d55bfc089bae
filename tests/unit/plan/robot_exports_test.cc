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

}  // namespace
}  // namespace covplan
