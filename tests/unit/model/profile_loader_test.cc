#include "core/model/profile_loader.h"

#include <gtest/gtest.h>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

TEST(ProfileLoader, BundledProfilesLoadByName) {
  for (const char* name : {"spot", "asterix"}) {
    auto r = LoadRobotProfile(name);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->name(), name);
    EXPECT_GT(r->footprint_length_m(), r->footprint_width_m() * 0.9);
    EXPECT_FALSE(r->body().empty());
  }
  auto vlp = LoadSensorProfile("vlp16");
  ASSERT_TRUE(vlp.ok()) << vlp.status();
  // The paper's config: 360° x ±60°, 0.45-10 m.
  EXPECT_EQ(vlp->horizontal_fov_deg(), 360.0);
  EXPECT_EQ(vlp->vertical_min_deg(), -60.0);
  EXPECT_EQ(vlp->max_range_m(), 10.0);
  EXPECT_TRUE(LoadSensorProfile("camera360").ok());
}

TEST(ProfileLoader, ErrorsSayWhatIsWrong) {
  EXPECT_EQ(LoadRobotProfile("no_such_robot").status().code(), absl::StatusCode::kNotFound);
  const std::string dir = testing_util::FreshDir("profiles");
  testing_util::WriteText(dir + "/broken.json", "{\"name\": \"x\", \"radius_m\": \"wide\"}");
  EXPECT_EQ(LoadRobotProfile(dir + "/broken.json").status().code(),
            absl::StatusCode::kInvalidArgument);
  testing_util::WriteText(dir + "/flat.json",
                          "{\"name\": \"flat\", \"footprint_length_m\": 1, \"footprint_width_m\": "
                          "1, \"radius_m\": 0.3, \"height_m\": 1, \"max_slope_deg\": 90}");
  const auto s = LoadRobotProfile(dir + "/flat.json").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("slope"), std::string::npos);
  testing_util::WriteText(dir + "/blind.json",
                          "{\"name\": \"blind\", \"horizontal_fov_deg\": 0, \"vertical_min_deg\": "
                          "-10, \"vertical_max_deg\": 10, \"min_range_m\": 5, \"max_range_m\": 1}");
  EXPECT_EQ(LoadSensorProfile(dir + "/blind.json").status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace covplan
