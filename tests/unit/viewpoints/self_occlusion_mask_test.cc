#include "core/viewpoints/self_occlusion_mask.h"

#include <gtest/gtest.h>

namespace covplan {
namespace {

v1::RobotProfile RobotWithBody() {
  v1::RobotProfile r;
  auto* box = r.add_body()->mutable_box();  // a 1 x 0.6 m body, top 0.3 m below the sensor
  box->mutable_center_m()->set_z(0.4);
  box->mutable_size_m()->set_x(1.0);
  box->mutable_size_m()->set_y(0.6);
  box->mutable_size_m()->set_z(0.2);
  auto* mast = r.add_body()->mutable_cylinder();  // a mast 0.5 m behind the sensor
  mast->mutable_center_m()->set_x(-0.5);
  mast->mutable_center_m()->set_z(1.0);
  mast->set_radius_m(0.05);
  mast->set_height_m(1.0);
  return r;
}

TEST(SelfOcclusionMask, BodyBlocksDownwardDirectionsOnly) {
  Pose3 mount{{0, 0, 0.8f}, Eigen::Quaternionf::Identity()};
  const SelfOcclusionMask mask(RobotWithBody(), mount);
  EXPECT_TRUE(mask.Blocked({0, 0, -1}));      // straight down onto the body
  EXPECT_TRUE(mask.Blocked({0.5f, 0, -1}));   // body edge at x = 0.5, 0.3 m down: within
  EXPECT_FALSE(mask.Blocked({1, 0, -0.3f}));  // passes beyond the body's front edge
  EXPECT_FALSE(mask.Blocked({0, 0, 1}));
  EXPECT_FALSE(mask.Blocked({1, 0, 0}));
  EXPECT_TRUE(mask.Blocked({-1, 0, 0}));      // the mast behind, at sensor height
  EXPECT_FALSE(mask.Blocked({-1, 0.3f, 0}));  // beside the mast
  EXPECT_GT(mask.blocked_fraction(), 0.1);
  EXPECT_LT(mask.blocked_fraction(), 0.5);
}

TEST(SelfOcclusionMask, MountRotationIsApplied) {
  // Sensor pitched down 90°: its +x axis looks at the floor, onto the body.
  Pose3 mount{{0, 0, 0.8f}, RotationFromRpyDeg(0, 90, 0)};
  const SelfOcclusionMask mask(RobotWithBody(), mount);
  EXPECT_TRUE(mask.Blocked({1, 0, 0}));
  EXPECT_FALSE(mask.Blocked({-1, 0, 0}));
}

TEST(SelfOcclusionMask, SensorInsideTheBodyBlocksEverything) {
  Pose3 mount{{0, 0, 0.4f}, Eigen::Quaternionf::Identity()};
  EXPECT_GT(SelfOcclusionMask(RobotWithBody(), mount).blocked_fraction(), 0.99);
}

}  // namespace
}  // namespace covplan
