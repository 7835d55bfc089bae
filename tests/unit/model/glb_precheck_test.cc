#include "core/model/internal/glb_precheck.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>

#include "core/model/mesh_loader.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

void Put32(std::string& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// One triangle as GLB 2.0: a JSON chunk (space-padded to 4 bytes) and a BIN chunk of 9 floats.
std::string OneTriangleGlb() {
  std::string json =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
      R"("buffers":[{"byteLength":36}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[1,1,0]}]})";
  while (json.size() % 4 != 0) json.push_back(' ');
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::string bin(reinterpret_cast<const char*>(v), sizeof(v));
  std::string b = "glTF";
  Put32(b, 2);
  Put32(b, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  Put32(b, static_cast<uint32_t>(json.size()));
  Put32(b, 0x4E4F534A);
  b += json;
  Put32(b, static_cast<uint32_t>(bin.size()));
  Put32(b, 0x004E4942);
  b += bin;
  return b;
}

std::string Write(const std::string& name, const std::string& bytes) {
  return testing_util::WriteInFreshDir("glb_precheck", name, bytes);
}

TEST(GlbPrecheck, AValidFilePassesAndLoads) {
  const std::string path = Write("ok.glb", OneTriangleGlb());
  EXPECT_TRUE(internal::LooksLikeGlb(path));
  EXPECT_TRUE(internal::PrecheckGlb(path).ok()) << internal::PrecheckGlb(path);
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 1u);
}

// The fuzz finding: 18 KB announcing a 4.29 GB JSON chunk (assimp took 4.8 GB and 25 s).
TEST(GlbPrecheck, AChunkLongerThanTheFileIsRefusedAtOnce) {
  const std::string path =
      std::string(COVPLAN_SOURCE_TEST_DATA_DIR) + "/fuzz/mesh/assimp-glb-json-chunk-4gb.glb";
  const auto s = LoadMesh(path).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("announces 4294915000 bytes"), std::string::npos) << s;
}

TEST(GlbPrecheck, CutOffAndMalformedFilesAreRefused) {
  const std::string good = OneTriangleGlb();
  auto refused = [&](const std::string& name, const std::string& bytes, const std::string& why) {
    const auto s = internal::PrecheckGlb(Write(name, bytes));
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << name;
    EXPECT_NE(s.message().find(why), std::string::npos) << name << ": " << s;
  };
  refused("cut.glb", good.substr(0, good.size() - 10), "cut off");
  std::string v3 = good;
  v3[4] = 3;
  refused("v3.glb", v3, "version 3");
  std::string bin_first = good;
  bin_first[16] = 'B';  // the first chunk's type
  refused("bin_first.glb", bin_first, "not JSON");
  refused("short.glb", "glTF\x02", "no complete GLB header");
  // An OBJ is no GLB: not checked as one.
  EXPECT_FALSE(internal::LooksLikeGlb(testing_util::DataPath("artificial_building.obj")));
}

}  // namespace
}  // namespace covplan
