#include "core/viewpoints/sensor_model.h"

#include <gtest/gtest.h>

#include <random>

namespace covplan {
namespace {

Eigen::Vector3f Dir(double azimuth_deg, double elevation_deg, double r) {
  const double a = azimuth_deg * M_PI / 180, e = elevation_deg * M_PI / 180;
  return (r * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)))
      .cast<float>();
}

TEST(SensorModel, RangeAndFieldOfViewBoundaries) {
  SensorModel s{90.0, -20.0, 30.0, 0.5, 8.0};  // a limited camera
  const FovTest fast(s);
  struct Case {
    double az, el, r;
    bool in;
  };
  const Case cases[] = {
      {0, 0, 4, true},      {44.5, 0, 4, true},  {45.5, 0, 4, false}, {-44.5, 0, 4, true},
      {-45.5, 0, 4, false}, {0, 29.5, 4, true},  {0, 30.5, 4, false}, {0, -19.5, 4, true},
      {0, -20.5, 4, false}, {0, 0, 0.49, false}, {0, 0, 0.51, true},  {0, 0, 7.99, true},
      {0, 0, 8.01, false},  {180, 0, 4, false},  {40, 25, 4, true},   {135, 10, 4, false},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(s.Contains(Dir(c.az, c.el, c.r)), c.in) << c.az << " " << c.el << " " << c.r;
    EXPECT_EQ(fast(Dir(c.az, c.el, c.r)), c.in) << c.az << " " << c.el << " " << c.r;
  }
  // A 360° lidar ignores azimuth; ±60° elevation as in the paper's config.
  SensorModel lidar;
  EXPECT_TRUE(lidar.Contains(Dir(179, 59, 5)));
  EXPECT_FALSE(lidar.Contains(Dir(0, 61, 5)));
  EXPECT_FALSE(FovTest(lidar)(Eigen::Vector3f(0, 0, -3)));  // straight down
  SensorModel full{360, -90, 90, 0, 10};
  EXPECT_TRUE(FovTest(full)(Eigen::Vector3f(0, 0, -3)));
}

TEST(SensorModel, FastTestEqualsReference) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-12, 12);
  for (const SensorModel& s : {SensorModel{}, SensorModel{120, -45, 10, 0.3, 9}}) {
    const FovTest fast(s);
    for (int i = 0; i < 100000; ++i) {
      const Eigen::Vector3f d(u(rng), u(rng), u(rng));
      ASSERT_EQ(fast(d), s.Contains(d)) << d.transpose();
    }
  }
}

TEST(Pose3, ComposeAndInvert) {
  Pose3 base{{1, 2, 0}, RotationFromRpyDeg(0, 0, 90)};
  Pose3 mount{{0.5f, 0, 0.8f}, Eigen::Quaternionf::Identity()};
  const Pose3 sensor = base * mount;
  // The mount offset turns with the base yaw: 0.5 m forward is +y after a 90° yaw.
  EXPECT_TRUE(sensor.position.isApprox(Eigen::Vector3f(1, 2.5f, 0.8f), 1e-5f));
  const Pose3 back = sensor * mount.Inverse();
  EXPECT_TRUE(back.position.isApprox(base.position, 1e-5f));
  EXPECT_TRUE(sensor.ToLocal(sensor.ToWorld({1, 2, 3})).isApprox(Eigen::Vector3f(1, 2, 3), 1e-5f));
}

}  // namespace
}  // namespace covplan
