#include "core/model/bundle_store.h"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <filesystem>
#include <fstream>

#include "core/util/file_io.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;

v1::ConversionParams Params() {
  v1::ConversionParams p;
  *p.mutable_robot() = testing_util::Robot(0.3);
  p.set_seed(5);
  return p;
}

const std::string kModel = testing_util::DataPath("artificial_building.obj");

TEST(BundleStore, RoundTripIsEqual) {
  Context ctx;
  auto b = ConvertModel(kModel, Params(), ctx);
  ASSERT_TRUE(b.ok()) << b.status();
  const std::string dir = testing_util::FreshDir("bundle_rt");
  ASSERT_TRUE(SaveBundle(*b, dir).ok());
  auto l = LoadBundle(dir, b->manifest.key());
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ(l->mesh.vertices, b->mesh.vertices);
  EXPECT_EQ(l->mesh.triangles, b->mesh.triangles);
  EXPECT_EQ(l->mesh.element_names, b->mesh.element_names);
  ASSERT_EQ(l->targets.size(), b->targets.size());
  for (size_t i = 0; i < b->targets.size(); ++i) {
    EXPECT_EQ(l->targets[i].position, b->targets[i].position);
    EXPECT_EQ(l->targets[i].element, b->targets[i].element);
  }
  EXPECT_EQ(l->storeys.size(), b->storeys.size());
  EXPECT_TRUE(l->distance_field == b->distance_field);
  EXPECT_EQ(l->navmesh->Serialize(), b->navmesh->Serialize());
  EXPECT_EQ(l->occupancy->size(), b->occupancy->size());
  EXPECT_EQ(l->occupancy->getNumLeafNodes(), b->occupancy->getNumLeafNodes());
  EXPECT_EQ(l->manifest.stats().target_point_count(), b->targets.size());
  ASSERT_NE(l->rays, nullptr);
  EXPECT_TRUE(l->rays->Occluded({8, 4, 1}, {3, 4, 1}));  // through wall_w1
  ASSERT_NE(l->nav_layers, nullptr);
  EXPECT_EQ(l->nav_layers->Serialize(), b->nav_layers->Serialize());
}

// A bundle of an older covplan (no execution layers, no navigation floors) still loads; its
// execution layers are made from its mesh, the same as those the model stage stores.
TEST(BundleStore, BundleWithoutExecutionLayersLoadsAndGetsThem) {
  Context ctx;
  auto b = ConvertModel(kModel, Params(), ctx);
  ASSERT_TRUE(b.ok()) << b.status();
  const std::string dir = testing_util::FreshDir("bundle_old");
  ASSERT_TRUE(SaveBundle(*b, dir).ok());
  v1::BundleManifest m = b->manifest;
  m.clear_files();
  for (const auto& f : b->manifest.files()) {
    if (f.name() == "nav_layers.bin" || f.name() == "nav_floors.bin") {
      fs::remove(fs::path(dir) / f.name());
    } else {
      *m.add_files() = f;
    }
  }
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(m, &json, options).ok());
  testing_util::WriteText((fs::path(dir) / "manifest.json").string(), json);
  auto l = LoadBundle(dir, b->manifest.key());
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ(l->nav_layers, nullptr);
  auto layers = ExecutionLayers(*l, ctx);
  ASSERT_TRUE(layers.ok()) << layers.status();
  EXPECT_EQ((*layers)->Serialize(), b->nav_layers->Serialize());
}

TEST(BundleStore, SameRequestSameBundle) {
  Context c1, c2;
  auto a = ConvertModel(kModel, Params(), c1);
  auto b = ConvertModel(kModel, Params(), c2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->manifest.key(), b->manifest.key());
  ASSERT_EQ(a->targets.size(), b->targets.size());
  for (size_t i = 0; i < a->targets.size(); ++i) {
    ASSERT_EQ(a->targets[i].position, b->targets[i].position);
  }
}

TEST(BundleStore, KeyDependsOnBytesAndParametersNotPath) {
  const std::string dir = testing_util::FreshDir("bundle_key");
  fs::copy_file(kModel, dir + "/copy.obj");
  auto k1 = BundleKey(kModel, Params());
  auto k2 = BundleKey(dir + "/copy.obj", Params());
  v1::ConversionParams other = Params();
  other.set_octomap_resolution_m(0.1);
  auto k3 = BundleKey(kModel, other);
  v1::ConversionParams explicit_defaults = WithDefaults(Params());
  auto k4 = BundleKey(kModel, explicit_defaults);
  v1::ConversionParams empty_selection = Params();
  empty_selection.mutable_target();  // present but empty: the complete model, like unset
  auto k5 = BundleKey(kModel, empty_selection);
  ASSERT_TRUE(k1.ok() && k2.ok() && k3.ok() && k4.ok() && k5.ok());
  EXPECT_EQ(*k1, *k5);
  EXPECT_EQ(*k1, *k2);
  EXPECT_NE(*k1, *k3);
  EXPECT_EQ(*k1, *k4);
}

TEST(BundleStore, CacheHitThenCorruptionIsRebuilt) {
  const std::string cache = testing_util::FreshDir("bundle_cache");
  Context c1;
  auto first = LoadOrConvert(kModel, Params(), cache, c1);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_FALSE(first->cache_hit);
  Context c2;
  auto second = LoadOrConvert(kModel, Params(), cache, c2);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second->cache_hit);
  EXPECT_EQ(second->dir, first->dir);
  EXPECT_EQ(c2.Seconds("navmesh"), 0.0) << "a cache hit converts nothing";

  // Flip one byte of the distance field: the checksum catches it; the cache rebuilds.
  const std::string sdf = first->dir + "/distance_field.bin";
  auto bytes = ReadFile(sdf);
  ASSERT_TRUE(bytes.ok());
  (*bytes)[bytes->size() / 2] ^= 0x5a;
  ASSERT_TRUE(WriteFileAtomic(sdf, *bytes).ok());
  EXPECT_EQ(LoadBundle(first->dir, "").status().code(), absl::StatusCode::kDataLoss);
  Context c3;
  auto third = LoadOrConvert(kModel, Params(), cache, c3);
  ASSERT_TRUE(third.ok()) << third.status();
  EXPECT_FALSE(third->cache_hit);
  ASSERT_FALSE(c3.warnings().empty());
  EXPECT_NE(c3.warnings()[0].find("unusable"), std::string::npos);
  EXPECT_TRUE(LoadBundle(first->dir, "").ok());
}

TEST(BundleStore, ForeignOrBrokenBundlesAreRejected) {
  Context ctx;
  auto b = ConvertModel(kModel, Params(), ctx);
  ASSERT_TRUE(b.ok());
  const std::string dir = testing_util::FreshDir("bundle_foreign");
  ASSERT_TRUE(SaveBundle(*b, dir).ok());
  EXPECT_EQ(LoadBundle(dir, "someotherkey").status().code(), absl::StatusCode::kFailedPrecondition);
  fs::remove(dir + "/navmesh.bin");
  EXPECT_EQ(LoadBundle(dir, "").status().code(), absl::StatusCode::kDataLoss);
  testing_util::WriteText(dir + "/manifest.json", "{not json");
  EXPECT_EQ(LoadBundle(dir, "").status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(LoadBundle(testing_util::FreshDir("bundle_none"), "").status().code(),
            absl::StatusCode::kNotFound);
}

TEST(BundleStore, BadParametersAreExplained) {
  Context ctx;
  v1::ConversionParams p = Params();
  p.set_octomap_resolution_m(-1);
  EXPECT_EQ(ConvertModel(kModel, p, ctx).status().code(), absl::StatusCode::kInvalidArgument);
  p = Params();
  p.mutable_robot()->set_radius_m(0);
  EXPECT_EQ(ConvertModel(kModel, p, ctx).status().code(), absl::StatusCode::kInvalidArgument);
  p = Params();
  p.mutable_transform()->set_scale(1000);  // metres read as millimetres, the other way round
  const auto s = ConvertModel(kModel, p, ctx).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("--scale"), std::string::npos);
}

TEST(BundleStore, SeparateTargetFile) {
  // Cover only a 1 m box standing in the hall: the targets come from that file, the navmesh
  // and occupancy from the complete model.
  const std::string dir = testing_util::FreshDir("bundle_target");
  testing_util::WriteText(
      dir + "/target.obj",
      "o column\nv 8 4 0\nv 9 4 0\nv 9 5 0\nv 8 5 0\n"
      "v 8 4 1\nv 9 4 1\nv 9 5 1\nv 8 5 1\n"
      "f 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  v1::ConversionParams p = Params();
  p.mutable_target()->set_target_file(dir + "/target.obj");
  Context ctx;
  auto b = ConvertModel(kModel, p, ctx);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_NEAR(b->manifest.stats().target_area_m2(), 4.0, 1e-4);
  EXPECT_GT(b->targets.size(), 300u);
  for (const auto& t : b->targets) {
    EXPECT_GE(t.position.x(), 8.0f - 1e-4f);
    EXPECT_LE(t.position.x(), 9.0f + 1e-4f);
  }
  EXPECT_EQ(b->target_element_names.front(), "column");
  EXPECT_EQ(b->manifest.stats().triangle_count(), 272u);
  // The target file's bytes are part of the key; its path is not.
  auto k1 = BundleKey(kModel, p);
  fs::copy_file(dir + "/target.obj", dir + "/same.obj");
  p.mutable_target()->set_target_file(dir + "/same.obj");
  auto k2 = BundleKey(kModel, p);
  ASSERT_TRUE(k1.ok() && k2.ok());
  EXPECT_EQ(*k1, *k2);
  EXPECT_NE(*k1, *BundleKey(kModel, Params()));
  p.mutable_target()->set_target_file(dir + "/missing.obj");
  EXPECT_EQ(ConvertModel(kModel, p, ctx).status().code(), absl::StatusCode::kNotFound);
}

TEST(BundleStore, CancelledConversionStops) {
  std::atomic<bool> cancel{true};
  Context ctx;
  ctx.set_cancel_token(&cancel);
  EXPECT_EQ(ConvertModel(kModel, Params(), ctx).status().code(), absl::StatusCode::kCancelled);
}

TEST(BundleStore, StoreysAndTargetsOfTheArtificialBuilding) {
  Context ctx;
  auto b = ConvertModel(kModel, Params(), ctx);
  ASSERT_TRUE(b.ok());
  const auto& st = b->manifest.stats();
  ASSERT_EQ(st.storeys_size(), 1);
  EXPECT_GT(st.storeys(0).walkable_area_m2(), 100.0);
  EXPECT_LT(st.storeys(0).walkable_area_m2(), 184.0);
  // Leaf 0.1 m on ~987 m² of surface: roughly one target per 0.01 m².
  EXPECT_GT(st.target_point_count(), 60000u);
  EXPECT_LT(st.target_point_count(), 120000u);
  for (const auto& t : b->targets) ASSERT_EQ(t.storey, 0);
  EXPECT_GT(st.occupied_voxel_count(), 0u);
  EXPECT_GT(st.sdf_voxel_count(), 0u);
}

}  // namespace
}  // namespace covplan
