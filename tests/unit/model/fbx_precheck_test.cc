#include "core/model/internal/fbx_precheck.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cstdint>
#include <regex>
#include <string>
#include <vector>

#include "core/model/building_generator.h"
#include "core/model/mesh_loader.h"
#include "core/util/file_io.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

using namespace std::string_literals;

// A binary FBX (version 7400: 32-bit record fields) built by hand, as the format is laid out.
struct Node {
  std::string name;
  int property_count = 0;
  std::string properties;
  std::vector<Node> children;
};

void Put32(std::string* out, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) (*out)[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

std::string Le(uint64_t v, int bytes) {
  std::string s;
  for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  return s;
}

// (Appended one by one: GCC 12's -Wrestrict misfires on "L" + std::string&&.)
std::string L(int64_t v) {
  std::string s = "L";
  s += Le(static_cast<uint64_t>(v), 8);
  return s;
}
std::string I(int32_t v) {
  std::string s = "I";
  s += Le(static_cast<uint32_t>(v), 4);
  return s;
}
std::string S(const std::string& v) {
  std::string s = "S";
  s += Le(v.size(), 4);
  s += v;
  return s;
}

void Emit(const Node& n, std::string* out) {
  const size_t start = out->size();
  out->append(12, '\0');
  out->push_back(static_cast<char>(n.name.size()));
  *out += n.name + n.properties;
  for (const Node& c : n.children) Emit(c, out);
  if (!n.children.empty()) out->append(13, '\0');
  Put32(out, start, static_cast<uint32_t>(out->size()));
  Put32(out, start + 4, static_cast<uint32_t>(n.property_count));
  Put32(out, start + 8, static_cast<uint32_t>(n.properties.size()));
}

// A whole file: the header, the top-level records, the closing all-zero record.
std::string File(const std::vector<Node>& top) {
  std::string out =
      std::string("Kaydara FBX Binary  ", 20) + std::string("\0\x1a\0", 3) + Le(7400, 4);
  for (const Node& n : top) Emit(n, &out);
  out.append(13, '\0');
  return out;
}

std::string BinaryFbx(const std::vector<std::pair<int64_t, int64_t>>& connections) {
  Node objects{"Objects", 0, "", {}};
  for (int64_t id : {10, 11, 12}) {
    objects.children.push_back({"Model", 3, L(id) + S("Model::m") + S("Null"), {}});
  }
  objects.children.push_back({"Geometry", 3, L(20) + S("Geometry::g") + S("Mesh"), {}});
  Node links{"Connections", 0, "", {}};
  for (const auto& [child, parent] : connections) {
    links.children.push_back({"C", 3, S("OO") + L(child) + L(parent), {}});
  }
  return File({objects, links});
}

TEST(FbxPrecheck, BinaryModelTreesPassAndCyclesAreRefused) {
  // 10 under the root, 11 and 12 under 10, the geometry under 12 and connected back to 10:
  // only Models make the node tree.
  EXPECT_TRUE(
      internal::PrecheckFbx(BinaryFbx({{10, 0}, {11, 10}, {12, 10}, {20, 12}, {10, 20}})).ok());
  const auto self = internal::PrecheckFbx(BinaryFbx({{10, 0}, {11, 10}, {11, 11}}));
  EXPECT_EQ(self.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(self.message().find("Model 11 is its own ancestor"), std::string::npos) << self;
  const auto loop = internal::PrecheckFbx(BinaryFbx({{10, 0}, {11, 10}, {12, 11}, {10, 12}}));
  EXPECT_EQ(loop.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(loop.message().find("its connections form a cycle"), std::string::npos) << loop;
}

// A Geometry's Layer without its index: assimp 5.2 read the index from a token that is not there
// (a null read; the first case is the fbx fuzz target's input, minimised).
TEST(FbxPrecheck, AGeometryLayerWithoutItsIndexIsRefused) {
  const std::string ascii =
      "FBXHeaderExtension:{FBXVersion:7500}Objects:{Geometry:1000001,\"\",\"Mesh\"{Vertices: *0{a: "
      "}Layer:PolygonVertexIndex:*4{a:}}Model:1000025,\"\",\"\"{}}Connections:{C:\"\",1000025 0\n"
      "C:\"\",1000001,1000025}";
  const auto s = internal::PrecheckFbx(ascii);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("a Layer without its index"), std::string::npos) << s;
  std::string indexed = ascii;
  indexed.replace(indexed.find("Layer:"), 6, "Layer: 0 {}");
  EXPECT_TRUE(internal::PrecheckFbx(indexed).ok());

  auto binary = [](int layer_properties) {
    Node layer{"Layer", layer_properties, layer_properties > 0 ? I(0) : "", {}};
    Node geometry{"Geometry", 3, L(20) + S("Geometry::g") + S("Mesh"), {layer}};
    return File({{"Objects", 0, "", {geometry}}});
  };
  EXPECT_FALSE(internal::PrecheckFbx(binary(0)).ok());
  EXPECT_TRUE(internal::PrecheckFbx(binary(1)).ok());
}

// A Model property of a type assimp 5.2's node metadata cannot hold: it aborted on an assertion
// (the fbx fuzz target's input, minimised, first).
TEST(FbxPrecheck, AModelPropertyAssimpCannotConvertIsRefused) {
  const std::string ascii =
      "FBXHeaderExtension:{FBXVersion:7500}\nObjects:{Model:1000031,\"\",\"\"{Properties70:{P: "
      "\"p\",\"KTime\",\"\",\"\",4}}}Connections:{C:\"\",1000031,0}";
  const auto s = internal::PrecheckFbx(ascii);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("a property 'p' of type KTime"), std::string::npos) << s;
  std::string readable = ascii;
  readable.replace(readable.find("KTime"), 5, "int");
  EXPECT_TRUE(internal::PrecheckFbx(readable).ok());

  auto binary = [](const std::string& type) {
    Node p{"P", 5, S("Color") + S(type) + S("") + S("A") + I(1), {}};
    Node model{"Model", 3, L(10) + S("Model::m") + S("Null"), {{"Properties70", 0, "", {p}}}};
    return File({{"Objects", 0, "", {model}}});
  };
  EXPECT_FALSE(internal::PrecheckFbx(binary("ColorAndAlpha")).ok());
  EXPECT_TRUE(internal::PrecheckFbx(binary("ColorRGB")).ok());
}

// A file the check cannot parse is assimp's to refuse: the check does not guess.
TEST(FbxPrecheck, UnparsableFilesAreLeftToTheImporter) {
  const std::string cyclic = BinaryFbx({{10, 0}, {10, 10}});
  EXPECT_FALSE(internal::PrecheckFbx(cyclic).ok());
  for (size_t cut : {size_t{10}, size_t{30}, cyclic.size() / 2, cyclic.size() - 20}) {
    EXPECT_TRUE(internal::PrecheckFbx(cyclic.substr(0, cut)).ok()) << cut;
  }
  EXPECT_TRUE(
      internal::PrecheckFbx("Objects: { Model: 1 { } } Connections: { C: \"OO\", 1, 1 ").ok());
  // A stray '}' ends assimp's reading at the top level, not the check's (a fuzz input had its
  // cycle before one).
  EXPECT_FALSE(
      internal::PrecheckFbx("Objects: { Model: 1 { } } Connections: { C: \"OO\", 1, 1 } } X: {")
          .ok());
  EXPECT_TRUE(
      internal::PrecheckFbx("Objects: { Model: 1 { } } } Connections: { C: \"OO\", 1, 1 }").ok());
  EXPECT_TRUE(internal::PrecheckFbx("Connections: { C: \"OO\", 1, 1").ok());
  // A NUL byte once stopped the tokeniser from moving on (the fbx fuzz target's 4-byte hang).
  EXPECT_TRUE(internal::PrecheckFbx("\0nL\n"s).ok());
  EXPECT_FALSE(
      internal::PrecheckFbx("Objects: { Model: 7 {\0} }\0\nConnections: { C: \"OO\", 7, 7 }"s)
          .ok());
}

// The fuzz finding's shape, on a file assimp wrote: a Model connected to itself made assimp 5.2
// recurse until the stack overflowed; the loader refuses it before assimp sees it.
TEST(FbxPrecheck, AnAsciiModelThatIsItsOwnParentIsRefusedBeforeAssimp) {
  const std::string dir = testing_util::FreshDir("fbx_precheck");
  const std::string obj = dir + "/box.obj";
  ASSERT_TRUE(
      WriteObj(testing_util::MakeBox(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(2, 3, 1)), obj)
          .ok());
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(obj, aiProcess_Triangulate);
  ASSERT_NE(scene, nullptr);
  const std::string fbx = dir + "/box.fbx";
  ASSERT_EQ(Assimp::Exporter().Export(scene, "fbxa", fbx), aiReturn_SUCCESS);
  auto text = ReadFile(fbx);
  ASSERT_TRUE(text.ok());
  EXPECT_TRUE(internal::PrecheckFbx(*text).ok());
  ASSERT_TRUE(LoadMesh(fbx).ok());

  // The Model under the root ("C: "OO", M, 0"), then something else under M made M itself.
  std::smatch root;
  ASSERT_TRUE(std::regex_search(*text, root, std::regex("C: \"OO\", (\\d+), 0\n")));
  const std::string model = root[1];
  const std::regex child("C: \"OO\", \\d+, " + model + "\n");
  std::smatch under;
  ASSERT_TRUE(std::regex_search(*text, under, child));
  std::string cyclic = *text;
  cyclic.replace(under.position(0), under.length(0), "C: \"OO\", " + model + ", " + model + "\n");
  testing_util::WriteText(fbx, cyclic);
  const auto s = LoadMesh(fbx).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("Model " + model + " is its own ancestor"), std::string::npos) << s;
}

}  // namespace
}  // namespace covplan
