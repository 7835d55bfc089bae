#include "core/viewpoints/candidate_generator.h"

#include <gtest/gtest.h>

#include "core/model/building_generator.h"
#include "core/model/profile_loader.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using Info = ArtificialBuildingInfo;

class Candidates : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { bundle_ = &testing_util::ArtificialBundle(); }
  static const ModelBundle* bundle_;
  const Eigen::Vector3f start_{1.5f, 1.5f, 0};
};
const ModelBundle* Candidates::bundle_ = nullptr;

TEST_F(Candidates, OnlyOnTheReachableFloorAndSeeded) {
  const SensorModel lidar;
  const Pose3 mount = MountPose(bundle_->manifest.params().robot());
  CandidateOptions o;
  o.seed = 4;
  auto a = GenerateCandidates(*bundle_, start_, o, lidar, mount);
  ASSERT_TRUE(a.ok()) << a.status();
  // ~120 m² reachable at 0.6 m spacing: ~330 positions, like the paper's 327.
  EXPECT_GT(a->candidates.size(), 250u);
  EXPECT_LT(a->candidates.size(), 450u);
  const auto reach = bundle_->navmesh->ReachableFrom(a->start.polygon);
  size_t on_platform = 0;
  for (const auto& c : a->candidates) {
    EXPECT_TRUE(std::binary_search(reach.begin(), reach.end(), c.polygon));
    // Never in the doorless room (x 12.1..15.8, y 8.6..11.3).
    EXPECT_FALSE(c.base.position.x() > 12.1f && c.base.position.y() > 8.6f);
    on_platform += c.base.position.z() > 0.45f;
  }
  EXPECT_GT(on_platform, 10u) << "the raised part is reachable by the ramp";
  auto b = GenerateCandidates(*bundle_, start_, o, lidar, mount);
  ASSERT_EQ(a->candidates.size(), b->candidates.size());
  for (size_t i = 0; i < a->candidates.size(); ++i) {
    EXPECT_EQ(a->candidates[i].base.position, b->candidates[i].base.position);
  }
  o.seed = 5;
  auto c = GenerateCandidates(*bundle_, start_, o, lidar, mount);
  EXPECT_NE(a->candidates[0].base.position, c->candidates[0].base.position);
}

TEST_F(Candidates, OrientationsAndMountOffset) {
  const SensorModel camera{90, -30, 30, 0.3, 8};
  Pose3 mount{{0.4f, 0, 0.8f}, Eigen::Quaternionf::Identity()};
  CandidateOptions o;
  o.overlap_factor = 1.5;  // N = ceil(1.5 * 360 / 90) = 6
  o.min_count = 10;
  o.spacing_m = 5;
  auto set = GenerateCandidates(*bundle_, start_, o, camera, mount);
  ASSERT_TRUE(set.ok());
  ASSERT_EQ(set->candidates.size(), set->position_count * 6);
  for (const auto& c : set->candidates) {
    // The mount offset turns with the yaw: the sensor is 0.4 m ahead of the base, 0.8 m up.
    const Eigen::Vector3f forward = c.base.rotation * Eigen::Vector3f::UnitX();
    EXPECT_TRUE(c.sensor.position.isApprox(
        c.base.position + 0.4f * forward + Eigen::Vector3f(0, 0, 0.8f), 1e-4f));
  }
  const Eigen::Vector3f f1 = set->candidates[1].base.rotation * Eigen::Vector3f::UnitX();
  EXPECT_NEAR(std::atan2(f1.y(), f1.x()) * 180 / M_PI, 60.0, 1e-3);
}

TEST_F(Candidates, BadStartAndOptionsAreExplained) {
  const SensorModel lidar;
  const Pose3 mount;
  auto far = GenerateCandidates(*bundle_, {8, 4, 6}, CandidateOptions(), lidar, mount);
  EXPECT_EQ(far.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(far.status().message().find("from any traversable floor"), std::string::npos);
  CandidateOptions bad;
  bad.spacing_m = 0;
  EXPECT_EQ(GenerateCandidates(*bundle_, start_, bad, lidar, mount).status().code(),
            absl::StatusCode::kInvalidArgument);
  // From inside the doorless room only that room is reachable.
  const Eigen::Vector3f closed(static_cast<float>(Info::kClosedRoomPoint[0]),
                               static_cast<float>(Info::kClosedRoomPoint[1]), 0);
  auto inside = GenerateCandidates(*bundle_, closed, CandidateOptions(), lidar, mount);
  ASSERT_TRUE(inside.ok());
  EXPECT_LT(inside->reachable_area_m2, 11.0);
}

TEST_F(Candidates, DefaultStartIsOnTheLargestRegion) {
  auto start = DefaultStart(*bundle_);
  ASSERT_TRUE(start.ok());
  auto snapped = bundle_->navmesh->Snap(*start, 0.1);
  ASSERT_TRUE(snapped.ok());
  EXPECT_GT(bundle_->navmesh->Area(bundle_->navmesh->ReachableFrom(snapped->polygon)), 100.0);
}

}  // namespace
}  // namespace covplan
