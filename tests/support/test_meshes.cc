#include "tests/support/test_meshes.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/model/profile_loader.h"

namespace covplan::testing_util {

TriangleMesh MakeBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                     const std::string& name) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
  }
  static constexpr uint32_t kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                            {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : kQuads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  m.triangle_element.assign(m.triangles.size(), 0);
  m.element_names = {name};
  return m;
}

std::string DataPath(const std::string& relative) {
  return std::string(COVPLAN_SOURCE_DATA_DIR) + "/" + relative;
}

std::string SharedModelsDir() {
  if (const char* env = std::getenv("COVPLAN_SHARED_MODELS"); env != nullptr && *env != '\0') {
    return env;
  }
  return COVPLAN_SHARED_MODELS_DIR;
}

std::string SharedModelPath(const std::string& relative) {
  const std::string path = SharedModelsDir() + "/" + relative;
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) ? path : std::string();
}

std::string FreshDir(const std::string& name) {
#ifdef COVPLAN_TEST_TMP_DIR
  const std::string dir = std::string(COVPLAN_TEST_TMP_DIR) + "/covplan_" + name;
#else
  const std::string dir = ::testing::TempDir() + "/covplan_" + name;
#endif
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string WriteInFreshDir(const std::string& folder, const std::string& name,
                            const std::string& bytes) {
  const std::string path = FreshDir(folder + "_" + name) + "/" + name;
  WriteText(path, bytes);
  return path;
}

v1::RobotProfile Robot(double radius_m, double max_step_m, double height_m) {
  v1::RobotProfile r;
  r.set_name("test_robot");
  r.set_footprint_length_m(2 * radius_m);
  r.set_footprint_width_m(2 * radius_m);
  r.set_radius_m(radius_m);
  r.set_height_m(height_m);
  r.set_max_step_m(max_step_m);
  r.set_max_slope_deg(30);
  return r;
}

const ModelBundle& ArtificialBundle() {
  static const ModelBundle* bundle = [] {
    v1::ConversionParams p;
    *p.mutable_robot() = *LoadRobotProfile("spot");
    Context ctx;
    auto b = ConvertModel(DataPath("artificial_building.obj"), p, ctx);
    EXPECT_TRUE(b.ok()) << b.status();
    return new ModelBundle(std::move(*b));
  }();
  return *bundle;
}

}  // namespace covplan::testing_util
