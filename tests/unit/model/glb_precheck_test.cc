#include "core/model/internal/glb_precheck.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_format.h"
#include "core/model/internal/gltf_primitive_check.h"
#include "core/model/mesh_loader.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

void Put32(std::string& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// A GLB 2.0 file: the JSON chunk (space-padded to 4 bytes) and a BIN chunk.
std::string Glb(std::string json, const std::string& bin) {
  while (json.size() % 4 != 0) json.push_back(' ');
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

// One triangle as GLB 2.0: a BIN chunk of 9 floats.
std::string OneTriangleGlb() {
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  return Glb(
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
      R"("buffers":[{"byteLength":36}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[1,1,0]}]})",
      std::string(reinterpret_cast<const char*>(v), sizeof(v)));
}

// A triangle (primitive 0) and a second primitive `second` (JSON) over the same 3 vertices
// (accessor 0); accessor 1 is `index_count` unsigned ints from the bytes after the vertices,
// `indices`. In a GLB, or as a .gltf with the buffer as a base64 data URI.
struct TwoPrimitives {
  std::string second;
  std::vector<uint32_t> indices = {0, 1, 2};
  int index_count = 3;
};

std::string TwoPrimitivesJson(const TwoPrimitives& t, const std::string& buffer) {
  const size_t bytes = 36 + 4 * t.indices.size();
  return absl::StrFormat(
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}},%s]}],)"
      R"("buffers":[{"byteLength":%d%s}],"bufferViews":[)"
      R"({"buffer":0,"byteOffset":0,"byteLength":36},)"
      R"({"buffer":0,"byteOffset":36,"byteLength":%d}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[1,1,0]},)"
      R"({"bufferView":1,"componentType":5125,"count":%d,"type":"SCALAR"}]})",
      t.second, bytes, buffer, 4 * t.indices.size(), t.index_count);
}

std::string TwoPrimitivesBin(const TwoPrimitives& t) {
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::string bin(reinterpret_cast<const char*>(v), sizeof(v));
  for (uint32_t i : t.indices) Put32(bin, i);
  return bin;
}

std::string AsGlb(const TwoPrimitives& t) {
  return Glb(TwoPrimitivesJson(t, ""), TwoPrimitivesBin(t));
}

std::string AsGltf(const TwoPrimitives& t) {
  return TwoPrimitivesJson(t, R"(,"uri":"data:application/octet-stream;base64,)" +
                                  absl::Base64Escape(TwoPrimitivesBin(t)) + "\"");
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
  // The glb fuzz target: a GLB 1 header of length 0 announcing 4 GB of content (assimp
  // allocated it; the length check had wrapped around below 20).
  refused("glb1-length-0.glb", std::string("glTF\x01\0\0\0\0\0\0\0\0\0\0\xfa\0\0\0\0vt \0", 24),
          "announces 0 bytes, fewer than the header");
  // A .glb that is no binary glTF is not handed to assimp, which would try every other reader
  // on it (the glb fuzz target: one of them read past 14 bytes).
  const auto not_glb = LoadMesh(std::string(COVPLAN_SOURCE_TEST_DATA_DIR) +
                                "/fuzz/mesh/assimp-glb-without-magic-fallback-overflow.glb");
  EXPECT_NE(not_glb.status().message().find("must start with \"glTF\""), std::string::npos)
      << not_glb.status();
  // An OBJ is no GLB: not checked as one.
  EXPECT_FALSE(internal::LooksLikeGlb(testing_util::DataPath("artificial_building.obj")));
}

// The fuzz targets' line loops: indices that are bytes of text, far past the vertices; assimp
// dropped every segment and closed the loop through a null pointer. The second came with its
// "asset" key renamed, which assimp's glTF 2 reader took all the same.
TEST(GltfPrimitiveCheck, TheLineLoopsThatCrashedAssimpAreRefused) {
  const struct {
    const char* file;
    const char* why;
  } rows[] = {
      {"assimp-glb-line-loop-null-read.glb", "mesh 21 primitive 0: a line loop without a segment"},
      {"assimp-glb-line-loop-without-asset.glb",
       "mesh 5 primitive 0: a line loop without a segment"},
  };
  for (const auto& row : rows) {
    const auto s = LoadMesh(std::string(COVPLAN_SOURCE_TEST_DATA_DIR) + "/fuzz/mesh/" + row.file);
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument) << row.file;
    EXPECT_NE(s.status().message().find(row.why), std::string::npos) << s.status();
  }
}

// Each shape assimp 5.2 faults on is refused with its mesh, primitive and reason, in a GLB and
// in a .gltf carrying its buffer as a data URI.
TEST(GltfPrimitiveCheck, PrimitivesAssimpCannotImportAreRefused) {
  const struct {
    const char* name;
    TwoPrimitives primitive;
    const char* why;
  } rows[] = {
      {"mode 7",
       {R"({"attributes":{"POSITION":0},"mode":7})"},
       "its mode is not one of glTF's 0-6"},
      {"line strip of 1 index",
       {R"({"attributes":{"POSITION":0},"indices":1,"mode":3})", {0}, 1},
       "a line loop or strip of 1 indices"},
      {"line loop without vertices",
       {R"({"attributes":{},"mode":2})"},
       "a line loop or strip of 0 vertices"},
      {"triangle fan of 2 indices",
       {R"({"attributes":{"POSITION":0},"indices":1,"mode":6})", {0, 1}, 2},
       "a triangle strip or fan of 2 indices"},
      {"triangle strip of 1 index",
       {R"({"attributes":{"POSITION":0},"indices":1,"mode":5})", {2}, 1},
       "a triangle strip or fan of 1 indices"},
      {"line loop of only out-of-range segments",
       {R"({"attributes":{"POSITION":0},"indices":1,"mode":2})", {7, 0, 9}, 3},
       "a line loop without a segment between two of its 3 vertices"},
      {"line loop with indices past its buffer",
       {R"({"attributes":{"POSITION":0},"indices":1,"mode":2})", {0}, 3},
       "a line loop whose indices cannot be read from this file"},
      {"missing index accessor",
       {R"({"attributes":{"POSITION":0},"indices":9})"},
       "its indices name an accessor the file does not have"},
      {"missing position accessor",
       {R"({"attributes":{"POSITION":4}})"},
       "its attribute POSITION names an accessor"},
  };
  for (const auto& row : rows) {
    for (const bool glb : {true, false}) {
      const std::string path =
          Write(glb ? "t.glb" : "t.gltf", glb ? AsGlb(row.primitive) : AsGltf(row.primitive));
      const auto s = LoadMesh(path).status();
      EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << row.name << " glb " << glb;
      EXPECT_NE(s.message().find(std::string("glTF mesh 0 primitive 1: ") + row.why),
                std::string::npos)
          << row.name << " glb " << glb << ": " << s;
    }
  }
}

// Valid lines, strips and fans still load: the check refuses only what the importer mishandles.
TEST(GltfPrimitiveCheck, ValidLinesStripsAndFansLoad) {
  const TwoPrimitives rows[] = {
      {R"({"attributes":{"POSITION":0},"indices":1,"mode":2})", {2, 0, 1}, 3},  // line loop
      // A loop with one good segment among bad ones: assimp drops the bad ones and is fine.
      {R"({"attributes":{"POSITION":0},"indices":1,"mode":2})", {7, 0, 1, 9}, 4},
      {R"({"attributes":{"POSITION":0},"mode":2})"},                            // unindexed loop
      {R"({"attributes":{"POSITION":0},"indices":1,"mode":3})", {0, 1}, 2},     // line strip
      {R"({"attributes":{"POSITION":0},"indices":1,"mode":6})", {0, 1, 2}, 3},  // fan
      {R"({"attributes":{"POSITION":0},"mode":5})"},                            // strip
  };
  int row = 0;
  for (const auto& primitive : rows) {
    for (const bool glb : {true, false}) {
      const std::string path =
          Write(glb ? "ok.glb" : "ok.gltf", glb ? AsGlb(primitive) : AsGltf(primitive));
      auto mesh = LoadMesh(path);
      ASSERT_TRUE(mesh.ok()) << "row " << row << " glb " << glb << ": " << mesh.status();
      EXPECT_GE(mesh->triangles.size(), 1u) << "row " << row;
    }
    ++row;
  }
}

TEST(GltfPrimitiveCheck, TextThatIsNoGltfJsonIsRefused) {
  for (const std::string& text : {
           std::string(R"({"asset":{"version":"2.0"},"meshes":[)"),  // cut off
           AsGltf({R"({"attributes":{"POSITION":0},"mode":2.5})"}),  // a mode that is no integer
       }) {
    const auto s = LoadMesh(Write("broken.gltf", text));
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(s.status().message().find("glTF JSON does not parse"), std::string::npos)
        << s.status();
  }
}

// glTF 1.0 has objects where 2.0 has arrays: it is not read as 2.0 (assimp's glTF 1 reader
// takes it).
TEST(GltfPrimitiveCheck, Gltf1IsLeftToItsReader) {
  EXPECT_TRUE(internal::CheckGltfPrimitives(
                  R"({"asset":{"version":"1.0"},"meshes":{"m":{"primitives":[{"mode":9}]}}})", {})
                  .ok());
}

}  // namespace
}  // namespace covplan
