#include "core/viewpoints/visibility.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <iterator>

#include "core/model/building_generator.h"
#include "core/model/profile_loader.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using Eigen::Vector3f;
using testing_util::MakeBox;

// A closed 6 x 6 x 3 m room (floor, walls, ceiling slabs 0.2 m thick) with an inner wall.
ModelBundle ConvertRoom(bool inner_wall) {
  TriangleMesh room = MakeBox({-0.2f, -0.2f, -0.2f}, {6.2f, 6.2f, 0}, "floor");
  room.Append(MakeBox({-0.2f, -0.2f, 3}, {6.2f, 6.2f, 3.2f}, "ceiling"));
  room.Append(MakeBox({-0.2f, -0.2f, 0}, {0, 6.2f, 3}, "wall_w"));
  room.Append(MakeBox({6, -0.2f, 0}, {6.2f, 6.2f, 3}, "wall_e"));
  room.Append(MakeBox({0, -0.2f, 0}, {6, 0, 3}, "wall_s"));
  room.Append(MakeBox({0, 6, 0}, {6, 6.2f, 3}, "wall_n"));
  if (inner_wall) room.Append(MakeBox({4, 1, 0}, {4.2f, 5, 3}, "inner"));
  // A folder per test: CTest runs this file's tests in parallel processes.
  const std::string dir =
      testing_util::FreshDir(std::string(inner_wall ? "room_inner_" : "room_") +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
  EXPECT_TRUE(WriteObj(room, dir + "/room.obj").ok());
  v1::ConversionParams p;
  *p.mutable_robot() = testing_util::Robot(0.3);
  Context ctx;
  auto b = ConvertModel(dir + "/room.obj", p, ctx);
  EXPECT_TRUE(b.ok()) << b.status();
  return std::move(*b);
}

Candidate At(const Vector3f& sensor) {
  Candidate c;
  c.base.position = {sensor.x(), sensor.y(), 0};
  c.sensor.position = sensor;
  return c;
}

bool IsWall(const ModelBundle& b, const TargetPoint& t) {
  return b.target_element_names[t.element].rfind("wall_", 0) == 0;
}

TEST(Visibility, SensorInTheRoomCentreSeesEveryWallPoint) {
  const ModelBundle room = ConvertRoom(false);
  const SensorModel lidar;  // 360° x ±60°, 0.45-10 m
  Context ctx;
  VisibilityOptions no_mask;
  no_mask.checks = {Check::kRangeFov, Check::kBackfaceNormal, Check::kOcclusionEmbree};
  const std::vector<Candidate> centre = {At({3, 3, 1.5f})};
  auto r = ComputeRewards(room, centre, lidar, nullptr, no_mask, ctx);
  ASSERT_TRUE(r.ok()) << r.status();
  std::vector<char> seen(room.targets.size(), 0);
  for (uint32_t t : r->visible[0]) seen[t] = 1;
  size_t walls = 0, outer = 0;
  for (size_t t = 0; t < room.targets.size(); ++t) {
    const TargetPoint& p = room.targets[t];
    if (!IsWall(room, p)) continue;
    // Wall faces of the room's inside: within the room's box, facing its centre (the ends of
    // wall segments buried in the neighbouring wall face away from it).
    const bool inner_face = (p.position.array() >= Eigen::Array3f(-0.01f, -0.01f, 0.01f)).all() &&
                            (p.position.array() <= Eigen::Array3f(6.01f, 6.01f, 2.99f)).all() &&
                            p.normal.dot(Vector3f(3, 3, 1.5f) - p.position) > 0;
    if (inner_face) {
      ++walls;
      EXPECT_TRUE(seen[t]) << p.position.transpose();
    } else if ((p.position.array() < Eigen::Array3f(-0.05f, -0.05f, -0.05f)).any() ||
               (p.position.array() > Eigen::Array3f(6.05f, 6.05f, 3.05f)).any()) {
      outer += seen[t];  // outside faces of the room
    }
  }
  EXPECT_GT(walls, 5000u);
  EXPECT_EQ(outer, 0u) << "outside faces and wall tops cannot be seen from inside";

  // With a robot body: exactly the wall points whose direction the mask does not block.
  v1::RobotProfile robot = testing_util::Robot(0.3);
  auto* body = robot.add_body()->mutable_box();
  body->mutable_center_m()->set_z(1.0);
  body->mutable_size_m()->set_x(0.8);
  body->mutable_size_m()->set_y(0.5);
  body->mutable_size_m()->set_z(0.2);
  Pose3 mount{{0, 0, 1.5f}, Eigen::Quaternionf::Identity()};
  const SelfOcclusionMask mask(robot, mount);
  VisibilityOptions with_mask = no_mask;
  with_mask.checks.insert(with_mask.checks.begin() + 2, Check::kSelfMask);
  auto masked = ComputeRewards(room, centre, lidar, &mask, with_mask, ctx);
  ASSERT_TRUE(masked.ok());
  std::vector<uint32_t> expected;
  for (uint32_t t : r->visible[0]) {
    if (!mask.Blocked(room.targets[t].position - centre[0].sensor.position)) expected.push_back(t);
  }
  EXPECT_EQ(masked->visible[0].ToVector(), expected);
  EXPECT_LT(expected.size(), r->visible[0].size());
}

TEST(Visibility, PointBehindAWallIsInvisibleForBothBackends) {
  const ModelBundle room = ConvertRoom(true);
  const SensorModel lidar;
  Context ctx;
  const std::vector<Candidate> sensor = {At({2, 3, 1.5f})};
  for (Check occlusion : {Check::kOcclusionEmbree, Check::kOcclusionOctomap}) {
    VisibilityOptions o;
    o.checks = {Check::kRangeFov, Check::kBackfaceNormal, occlusion};
    auto r = ComputeRewards(room, sensor, lidar, nullptr, o, ctx);
    ASSERT_TRUE(r.ok());
    size_t behind = 0, front = 0;
    for (uint32_t t : r->visible[0]) {
      const Vector3f& p = room.targets[t].position;
      // The east wall's inner face behind the inner wall (x = 6, 1.5 < y < 4.5, low enough
      // that the line of sight crosses the inner wall below the ceiling).
      if (p.x() > 5.99f && p.y() > 1.6f && p.y() < 4.4f && p.z() < 2.5f) ++behind;
      if (std::abs(p.x() - 4.0f) < 0.01f && room.targets[t].normal.x() < 0)
        ++front;  // its west face
    }
    EXPECT_EQ(behind, 0u) << CheckName(occlusion);
    EXPECT_GT(front, 500u) << CheckName(occlusion);
  }
}

TEST(Visibility, BackFaceTestsRejectTheFarSideOfAWall) {
  const ModelBundle room = ConvertRoom(true);
  const SensorModel lidar;
  Context ctx;
  const std::vector<Candidate> sensor = {At({2, 3, 1.5f})};
  for (Check backface :
       {Check::kBackfaceNormal, Check::kBackfaceSdf, Check::kBackfaceSdfComponents}) {
    VisibilityOptions o;
    o.checks = {Check::kRangeFov, backface};  // no occlusion: only the back-face test decides
    auto r = ComputeRewards(room, sensor, lidar, nullptr, o, ctx);
    ASSERT_TRUE(r.ok());
    size_t far_side = 0, near_side = 0;
    for (uint32_t t : r->visible[0]) {
      const Vector3f& p = room.targets[t].position;
      // Away from the wall's edges and the floor and ceiling: within a few SDF voxels of an edge
      // the gradient bends around it, so the SDF tests are approximate there (one reason the
      // exact normal test is the default).
      if (p.y() < 1.3f || p.y() > 4.7f || p.z() < 0.3f || p.z() > 2.7f) continue;
      far_side += std::abs(p.x() - 4.2f) < 0.01f;   // the inner wall's east face
      near_side += std::abs(p.x() - 4.0f) < 0.01f;  // its west face, toward the sensor
    }
    EXPECT_EQ(far_side, 0u) << CheckName(backface);
    EXPECT_GT(near_side, 500u) << CheckName(backface);
  }
}

// Pairs of `b` missing from `a`, and whether `a` has none that `b` lacks.
struct Lost {
  uint64_t lost = 0, added = 0, total = 0;
};
Lost Compare(const RewardResult& a, const RewardResult& b) {
  Lost out;
  for (size_t c = 0; c < b.visible.size(); ++c) {
    std::vector<uint32_t> d;
    std::set_difference(b.visible[c].begin(), b.visible[c].end(), a.visible[c].begin(),
                        a.visible[c].end(), std::back_inserter(d));
    out.lost += d.size();
    d.clear();
    std::set_difference(a.visible[c].begin(), a.visible[c].end(), b.visible[c].begin(),
                        b.visible[c].end(), std::back_inserter(d));
    out.added += d.size();
    out.total += b.visible[c].size();
  }
  return out;
}

// The cull leaves out the cells behind the inner wall without tracing them, and loses next to
// nothing of what the exact chain sees; it never adds a pair.
TEST(Visibility, CullLeavesOutWhatAWallHides) {
  const ModelBundle room = ConvertRoom(true);
  const std::vector<Candidate> cands = {At({1.5f, 3, 1.0f}), At({2.5f, 1.5f, 0.6f}),
                                        At({5.1f, 3, 1.0f})};
  SensorModel sensor;
  sensor.max_range_m = 20;
  VisibilityOptions exact, cull;
  exact.checks = cull.checks = {Check::kRangeFov, Check::kBackfaceNormal, Check::kOcclusionEmbree};
  exact.cull_samples = 0;
  Context ctx;
  auto a = ComputeRewards(room, cands, sensor, nullptr, exact, ctx);
  auto b = ComputeRewards(room, cands, sensor, nullptr, cull, ctx);
  ASSERT_TRUE(a.ok() && b.ok());
  const Lost d = Compare(*b, *a);
  EXPECT_EQ(d.added, 0u);
  EXPECT_LE(d.lost, d.total / 200) << d.lost << " of " << d.total;
  EXPECT_GT(b->stats.culled, 0u);
  EXPECT_EQ(a->stats.culled, 0u);
  const int e = static_cast<int>(Check::kOcclusionEmbree);
  EXPECT_LT(b->stats.tested[e] + b->stats.cull_rays, a->stats.tested[e]);
}

// On a storey building seen from the ground floor, the storey above is behind its slab: most
// of it is culled, and the ground floor's pairs are kept.
TEST(Visibility, CullLeavesOutTheStoreyAbove) {
  StoreyBuildingOptions o;
  o.storeys = 2;
  const std::string dir = testing_util::FreshDir("cull_storeys");
  ASSERT_TRUE(WriteObj(GenerateStoreyBuilding(o), dir + "/storeys.obj").ok());
  v1::ConversionParams p;
  *p.mutable_robot() = testing_util::Robot(0.3);
  Context ctx;
  auto b = ConvertModel(dir + "/storeys.obj", p, ctx);
  ASSERT_TRUE(b.ok()) << b.status();
  std::vector<Candidate> cands;
  for (float x = 2; x < 22; x += 4) cands.push_back(At({x, 7, 1.2f}));
  SensorModel sensor;  // a full sphere: the storey above is in view but for its slab
  sensor.vertical_min_deg = -90;
  sensor.vertical_max_deg = 90;
  sensor.max_range_m = 10;
  VisibilityOptions exact, cull;
  exact.checks = cull.checks = {Check::kRangeFov, Check::kBackfaceNormal, Check::kOcclusionEmbree};
  exact.cull_samples = 0;
  auto a = ComputeRewards(*b, cands, sensor, nullptr, exact, ctx);
  auto c = ComputeRewards(*b, cands, sensor, nullptr, cull, ctx);
  ASSERT_TRUE(a.ok() && c.ok());
  const Lost d = Compare(*c, *a);
  EXPECT_EQ(d.added, 0u);
  EXPECT_LE(d.lost, d.total / 200) << d.lost << " of " << d.total;
  uint64_t above = 0;  // targets on the upper storey within range of some candidate
  for (const auto& t : b->targets) above += t.position.z() > o.storey_height_m + 0.1f;
  EXPECT_GT(c->stats.culled, above / 2) << c->stats.culled << " culled, " << above << " above";
  EXPECT_GT(c->stats.slab_culled, above / 4) << "much of it behind the slab, without a ray";
  EXPECT_LE(c->stats.slab_culled, c->stats.culled);
  const int r = static_cast<int>(Check::kRangeFov);
  EXPECT_LT(c->stats.tested[r], a->stats.tested[r] * 7 / 10);  // the culled cells cost no test
}

class ArtificialBuilding : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { bundle_ = &testing_util::ArtificialBundle(); }
  static const ModelBundle* bundle_;
};
const ModelBundle* ArtificialBuilding::bundle_ = nullptr;

TEST_F(ArtificialBuilding, OctomapAndEmbreeAgree) {
  const v1::RobotProfile& robot = bundle_->manifest.params().robot();
  const SensorModel lidar;
  CandidateOptions co;
  co.min_count = 60;
  co.spacing_m = 1.5;
  auto set = GenerateCandidates(*bundle_, {1.5f, 1.5f, 0}, co, lidar, MountPose(robot));
  ASSERT_TRUE(set.ok()) << set.status();
  Context ctx;
  VisibilityOptions embree, octomap;
  embree.checks = {Check::kRangeFov, Check::kBackfaceNormal, Check::kOcclusionEmbree};
  octomap.checks = {Check::kRangeFov, Check::kBackfaceNormal, Check::kOcclusionOctomap};
  auto a = ComputeRewards(*bundle_, set->candidates, lidar, nullptr, embree, ctx);
  auto b = ComputeRewards(*bundle_, set->candidates, lidar, nullptr, octomap, ctx);
  ASSERT_TRUE(a.ok() && b.ok());
  uint64_t differ = 0, tested = 0;
  for (size_t c = 0; c < set->candidates.size(); ++c) {
    std::vector<uint32_t> sym;
    std::set_symmetric_difference(a->visible[c].begin(), a->visible[c].end(), b->visible[c].begin(),
                                  b->visible[c].end(), std::back_inserter(sym));
    differ += sym.size();
  }
  tested = uint64_t{set->candidates.size()} * bundle_->targets.size();
  const double agreement = 1.0 - static_cast<double>(differ) / tested;
  RecordProperty("agreement_percent", std::to_string(100 * agreement));
  EXPECT_GE(agreement, 0.95);
}

TEST_F(ArtificialBuilding, RewardIsTheSameForAnyThreadCount) {
  ViewpointRequest request;
  request.sensor = *LoadSensorProfile("vlp16");
  request.start = Vector3f(1.5f, 1.5f, 0);
  request.candidates.min_count = 40;
  request.candidates.spacing_m = 2.0;
  request.seed = 3;
  Context ctx;
  std::vector<std::vector<uint32_t>> visible[2];
  std::vector<uint32_t> chosen[2];
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    auto r = ComputeViewpoints(*bundle_, request, ctx);
    ASSERT_TRUE(r.ok()) << r.status();
    visible[threads - 1] = r->rewards.visible.ToLists();
    chosen[threads - 1] = r->selection.chosen;
  }
  EXPECT_EQ(visible[0], visible[1]);
  EXPECT_EQ(chosen[0], chosen[1]);
  EXPECT_FALSE(chosen[0].empty());
}

// The reward stage counts its candidates: done of total, never backwards, all of them at the end,
// and its fraction is done / total (short of 1: the stage's end reports that).
TEST_F(ArtificialBuilding, RewardProgressCountsCandidates) {
  std::vector<Candidate> candidates;
  for (int i = 0; i < 300; ++i) candidates.push_back(At({1.5f + 0.05f * i, 1.5f, 1.2f}));
  std::vector<ProgressReport> reports;
  Context ctx(nullptr, [&](const ProgressReport& r) { reports.push_back(r); });
  VisibilityOptions options;
  options.checks = {Check::kRangeFov, Check::kBackfaceNormal, Check::kOcclusionEmbree};
  ASSERT_TRUE(ComputeRewards(*bundle_, candidates, SensorModel(), nullptr, options, ctx).ok());
  ASSERT_GE(reports.size(), 2u) << "a report per chunk of candidates";
  uint64_t last = 0;
  for (const ProgressReport& r : reports) {
    EXPECT_EQ(r.stage, "reward");
    EXPECT_EQ(r.items_total, candidates.size());
    EXPECT_EQ(r.items_unit, "candidates");
    EXPECT_GT(r.items_done, last);
    EXPECT_NEAR(r.fraction, 0.999 * r.items_done / r.items_total, 1e-12);
    last = r.items_done;
  }
  EXPECT_EQ(last, candidates.size());
}

TEST_F(ArtificialBuilding, ParseChecks) {
  EXPECT_EQ(*ParseCheck("occlusion_octomap"), Check::kOcclusionOctomap);
  const auto bad = ParseCheck("xray");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("range_fov"), std::string::npos);
}

}  // namespace
}  // namespace covplan
