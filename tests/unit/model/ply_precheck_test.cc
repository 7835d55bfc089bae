#include "core/model/internal/ply_precheck.h"

#include <gtest/gtest.h>

#include "core/model/mesh_loader.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

const char kHeader[] =
    "ply\nformat binary_little_endian 1.0\ncomment one triangle\nelement vertex 3\n"
    "property float x\nproperty float y\nproperty float z\nelement face 1\n"
    "property list uchar int vertex_indices\nend_header\n";

std::string Body() {
  std::string b;
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  b.append(reinterpret_cast<const char*>(v), sizeof(v));
  b.push_back(3);
  const int f[3] = {0, 1, 2};
  b.append(reinterpret_cast<const char*>(f), sizeof(f));
  return b;
}

std::string Write(const std::string& name, const std::string& bytes) {
  return testing_util::WriteInFreshDir("ply_precheck", name, bytes);
}

TEST(PlyPrecheck, ACompleteBinaryFilePassesAndLoads) {
  const std::string path = Write("ok.ply", kHeader + Body());
  EXPECT_TRUE(internal::PrecheckPly(path).ok());
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 1u);
}

// Cut-off binary data: assimp 5.2 segfaults on such files, so the loader refuses them first.
TEST(PlyPrecheck, ATruncatedBinaryBodyIsRefused) {
  const std::string path = Write("cut.ply", kHeader + Body().substr(0, 20));
  const auto s = internal::PrecheckPly(path);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("cut off"), std::string::npos) << s;
  EXPECT_EQ(LoadMesh(path).status().code(), absl::StatusCode::kInvalidArgument);
}

// A header cut before end_header: assimp 5.2 loops forever on it.
TEST(PlyPrecheck, AHeaderWithoutEndIsRefused) {
  const std::string path = Write("head.ply", "ply\nformat ascii 1.0\nelement vertex 8\n");
  const auto s = LoadMesh(path).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("end_header"), std::string::npos) << s;
}

const char kAsciiHeader[] =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

TEST(PlyPrecheck, ACompleteAsciiFilePassesAndLoads) {
  // Blank lines and extra words are taken as assimp takes them.
  const std::string path =
      Write("ascii.ply", std::string(kAsciiHeader) + "0 0 0\n\n1 0 0 7\n0 1 0\r\n3 0 1 2\n");
  EXPECT_TRUE(internal::PrecheckPly(path).ok()) << internal::PrecheckPly(path);
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 1u);
}

// Each gave assimp 5.2 lines it does not have or a list it cannot hold: the 135-byte fuzz input
// (a cut-off body whose first value is 079999925) made it allocate 7.7 GB.
TEST(PlyPrecheck, AnAsciiBodyThatDoesNotMatchItsHeaderIsRefused) {
  const struct {
    const char* name;
    std::string body;
    const char* message;
  } kCases[] = {
      {"cut.ply", "0 0 0\n1 0 0\n", "announces 3 'vertex' elements, the data ends after 2"},
      {"no-face.ply", "0 0 0\n1 0 0\n0 1 0\n", "announces 1 'face' elements"},
      {"short.ply", "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "data line 2 ('vertex' 1) has fewer values"},
      {"long-list.ply", "0 0 0\n1 0 0\n0 1 0\n79999925 0 1 2\n",
       "a list length '79999925' its count type cannot hold (at most 255)"},
      {"negative.ply", "0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n", "a list length '-3'"},
      {"few-items.ply", "0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "a list of 4 values has only 3"},
  };
  for (const auto& c : kCases) {
    const std::string path = Write(c.name, kAsciiHeader + c.body);
    const auto s = internal::PrecheckPly(path);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(s.message().find(c.message), std::string::npos) << c.name << ": " << s;
    EXPECT_EQ(LoadMesh(path).status().code(), absl::StatusCode::kInvalidArgument) << c.name;
  }
}

TEST(PlyPrecheck, UnknownTypesAndFormatsAreRefused) {
  EXPECT_FALSE(internal::PrecheckPly(Write("t.ply",
                                           "ply\nformat ascii 1.0\nelement vertex 1\n"
                                           "property quaternion q\nend_header\n"))
                   .ok());
  EXPECT_FALSE(internal::PrecheckPly(Write("f.ply", "ply\nformat utf16 1.0\nend_header\n")).ok());
  EXPECT_FALSE(internal::PrecheckPly(Write("m.ply", "not a ply\n")).ok());
  // Assimp read this unknown element's count from its name: 92 GB (the ply fuzz target).
  const auto digits = internal::PrecheckPly(Write("d.ply",
                                                  "ply\nformat ascii 1.0\n"
                                                  "element 5555555555face 1\nproperty float x\n"
                                                  "end_header\n1\n"));
  EXPECT_NE(digits.message().find("an element name starting with a digit"), std::string::npos)
      << digits;
  const auto formats = internal::PrecheckPly(Write("two.ply",
                                                   "ply\nformat ascii 1.0\nelement vertex 1\n"
                                                   "property float x\nformat binary_little_endian "
                                                   "1.0\nend_header\nxxxx"));
  EXPECT_NE(formats.message().find("a second format line"), std::string::npos) << formats;
  EXPECT_FALSE(internal::PrecheckPly(Write("p.ply",
                                           "ply\nformat ascii 1.0\nproperty float x\n"
                                           "element vertex 1\nend_header\n1\n"))
                   .ok());
}

// "end_header" and a vertical tab: the end of the header to a whitespace-splitting reader, not to
// assimp, which read on for ever (the ply fuzz target's hang).
TEST(PlyPrecheck, ControlCharactersInTheHeaderAreRefused) {
  const auto s =
      internal::PrecheckPly(Write("vt.ply",
                                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                  "end_header\v0\n1\n"));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("control character (byte 0x0b)"), std::string::npos) << s;
  EXPECT_TRUE(internal::PrecheckPly(Write("tab.ply",
                                          "ply\r\nformat ascii 1.0\r\ncomment caf\xc3\xa9\r\n"
                                          "element vertex 1\r\nproperty\tfloat x\r\n"
                                          "end_header\r\n1\r\n"))
                  .ok());
}

}  // namespace
}  // namespace covplan
