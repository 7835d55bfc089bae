// plan.glb read back with tinygltf's loader (as Blender and three.js read a GLB: one JSON chunk,
// one BIN chunk): the node tree of plan_scene.h, a stop marker per stop where the plan puts it,
// the route's vertices, every triangle of the model in one storey node, every target in the
// point set of its coverage state.
#include "core/plan/plan_scene.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <map>

#include "core/plan/plan_export.h"
#include "core/plan/robot_exports.h"
#include "tests/unit/plan/artificial_plan.h"

namespace covplan {
namespace {

struct Scene {
  tinygltf::Model model;
  std::map<std::string, int> node_of;  // by name

  const tinygltf::Node& node(const std::string& name) const {
    return model.nodes[node_of.at(name)];
  }
  // The accessor of a node's mesh attribute or indices, with its count of elements.
  const tinygltf::Accessor* Accessor(const std::string& name, const char* attribute) const {
    const tinygltf::Node& n = node(name);
    if (n.mesh < 0) return nullptr;
    const tinygltf::Primitive& p = model.meshes[n.mesh].primitives.at(0);
    const int a = attribute == nullptr ? p.indices : p.attributes.at(attribute);
    return a < 0 ? nullptr : &model.accessors[a];
  }
  size_t PointCount(const std::string& name) const {
    const auto* a = Accessor(name, "POSITION");
    return a == nullptr ? 0 : a->count;
  }
  // Element i of a float VEC3 accessor.
  Eigen::Vector3f Vec3(const tinygltf::Accessor& a, size_t i) const {
    const tinygltf::BufferView& v = model.bufferViews[a.bufferView];
    const unsigned char* p = model.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset;
    float xyz[3];
    std::memcpy(xyz, p + i * 12, 12);
    return {xyz[0], xyz[1], xyz[2]};
  }
};

Scene Load(const std::string& glb) {
  Scene s;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  EXPECT_TRUE(loader.LoadBinaryFromMemory(&s.model, &error, &warning,
                                          reinterpret_cast<const unsigned char*>(glb.data()),
                                          static_cast<unsigned int>(glb.size())))
      << error;
  EXPECT_EQ(error, "");
  for (size_t i = 0; i < s.model.nodes.size(); ++i) {
    EXPECT_TRUE(s.node_of.emplace(s.model.nodes[i].name, static_cast<int>(i)).second)
        << "two nodes named " << s.model.nodes[i].name;
  }
  return s;
}

TEST(PlanScene, GlbHoldsTheBuildingRouteStopsAndTargetsByCoverage) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  const PlanResult& plan = testing_util::ArtificialPlan();
  ASSERT_GT(plan.plan.viewpoints_size(), 1);
  const std::vector<char> seen = plan.viewpoints.rewards.visible.Seen(bundle.targets.size());
  auto glb = EncodePlanGlb(bundle, plan, seen);
  ASSERT_TRUE(glb.ok()) << glb.status();
  ASSERT_EQ(glb->substr(0, 4), "glTF");
  const Scene s = Load(*glb);
  EXPECT_EQ(s.model.asset.version, "2.0");
  ASSERT_EQ(s.model.scenes.size(), 1u);
  ASSERT_EQ(s.model.scenes[0].nodes, std::vector<int>{s.node_of.at("covplan plan")});
  const tinygltf::Node& root = s.node("covplan plan");
  ASSERT_EQ(root.rotation.size(), 4u);  // z up -> y up
  EXPECT_NEAR(root.rotation[0], -std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(root.rotation[3], std::sqrt(0.5), 1e-9);
  EXPECT_EQ(root.extras.Get("stop_count").GetNumberAsInt(), plan.plan.viewpoints_size());
  const Eigen::Vector3d offset = OriginOffset(bundle);

  // Every triangle of the model in exactly one storey's node.
  size_t triangles = 0;
  for (size_t st = 0; st < bundle.storeys.size(); ++st) {
    const std::string name = "building storey " + std::to_string(st);
    ASSERT_TRUE(s.node_of.count(name)) << name;
    EXPECT_EQ(s.node(name).extras.Get("storey").GetNumberAsInt(), static_cast<int>(st));
    if (const auto* indices = s.Accessor(name, nullptr)) triangles += indices->count / 3;
  }
  EXPECT_EQ(triangles, bundle.mesh.triangle_count());

  // The route's vertices are the plan's, in the stored frame under the offset node.
  const auto* route = s.Accessor("route", "POSITION");
  ASSERT_NE(route, nullptr);
  ASSERT_EQ(route->count, static_cast<size_t>(plan.plan.route_size()));
  EXPECT_EQ(s.model.meshes[s.node("route").mesh].primitives[0].mode, TINYGLTF_MODE_LINE_STRIP);
  for (int i = 0; i < plan.plan.route_size(); ++i) {
    const Eigen::Vector3f p = s.Vec3(*route, i);
    EXPECT_NEAR(p.x() + offset.x(), plan.plan.route(i).x(), 1e-3);
    EXPECT_NEAR(p.y() + offset.y(), plan.plan.route(i).y(), 1e-3);
    EXPECT_NEAR(p.z() + offset.z(), plan.plan.route(i).z(), 1e-3);
  }

  // A marker per stop, at the robot's base, numbered in visiting order, the post up to the sensor.
  for (int k = 0; k < plan.plan.viewpoints_size(); ++k) {
    const std::string name = "stop " + std::to_string(k + 1);
    ASSERT_TRUE(s.node_of.count(name)) << name;
    const tinygltf::Node& n = s.node(name);
    const auto& v = plan.plan.viewpoints(k);
    ASSERT_EQ(n.translation.size(), 3u);
    EXPECT_NEAR(n.translation[0] + offset.x(), v.base_position().x(), 1e-3);
    EXPECT_NEAR(n.translation[1] + offset.y(), v.base_position().y(), 1e-3);
    EXPECT_EQ(n.extras.Get("order").GetNumberAsInt(), k + 1);
    EXPECT_EQ(n.extras.Get("visible_target_count").GetNumberAsInt(),
              static_cast<int>(v.visible_target_count()));
    const tinygltf::Node& sensor = s.node(name + " sensor");
    EXPECT_NEAR(sensor.translation[2], v.position().z() - v.base_position().z(), 1e-6);
    // A yaw about z, the stop's heading (as the nav2 export has it).
    EXPECT_NEAR(n.rotation[0], 0, 1e-12);
    EXPECT_NEAR(n.rotation[1], 0, 1e-12);
    EXPECT_NEAR(
        std::remainder(2 * std::atan2(n.rotation[2], n.rotation[3]) - StopHeadingRad(plan.plan, k),
                       2 * M_PI),
        0, 1e-9);
  }
  EXPECT_FALSE(s.node_of.count("stop " + std::to_string(plan.plan.viewpoints_size() + 1)));

  // The targets by coverage state.
  size_t covered = 0, uncovered = 0, unseen = 0;
  for (size_t t = 0; t < bundle.targets.size(); ++t) {
    const bool c = plan.viewpoints.selection.covered_mask[t];
    covered += c;
    uncovered += !c && seen[t];
    unseen += !c && !seen[t];
  }
  EXPECT_GT(covered, 0u);
  EXPECT_EQ(s.PointCount("targets covered"), covered);
  EXPECT_EQ(s.PointCount("targets not covered"), uncovered);
  EXPECT_EQ(s.PointCount("targets not observable"), unseen);
  EXPECT_EQ(root.extras.Get("covered_point_stride").GetNumberAsInt(), 1);

  // A scene of at most 10,000 points: every uncovered one, every k-th of the others.
  auto thin = EncodePlanGlb(bundle, plan, seen, 10000);
  ASSERT_TRUE(thin.ok());
  const Scene t = Load(*thin);
  const size_t k = (bundle.targets.size() + 9999) / 10000;
  EXPECT_EQ(t.node("covplan plan").extras.Get("covered_point_stride").GetNumberAsInt(),
            static_cast<int>(k));
  EXPECT_EQ(t.PointCount("targets not covered"), uncovered);
  const size_t others = t.PointCount("targets covered") + t.PointCount("targets not observable");
  EXPECT_EQ(others, (covered + unseen + k - 1) / k);
  EXPECT_LT(t.PointCount("targets covered"), covered / 2);
}

TEST(PlanScene, RefusesMasksOfAnotherTargetSet) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  const PlanResult& plan = testing_util::ArtificialPlan();
  std::vector<char> seen(bundle.targets.size() + 1, 1);
  EXPECT_EQ(EncodePlanGlb(bundle, plan, seen).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace covplan
