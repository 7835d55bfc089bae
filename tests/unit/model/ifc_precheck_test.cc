#include "core/model/internal/ifc_precheck.h"

#include <gtest/gtest.h>

#include <string>

#include "core/model/mesh_loader.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  return testing_util::WriteInFreshDir("ifc_precheck", name, text);
}

// Each of these made assimp 5.2 read through a wild pointer (the first: the ifc fuzz target's
// input, minimised); the loader refuses them before assimp sees them.
TEST(IfcPrecheck, AnEmptySchemaListIsRefused) {
  const std::pair<const char*, const char*> kCases[] = {
      {"min.ifc", "ISO-10303-21;\nFILE_SCHEMA(())\n4)"},
      {"spaces.ifc", "ISO-10303-21;\r\nHEADER;\r\n  FILE_SCHEMA ( ( ) );\r\nDATA;\r\nENDSEC;\r\n"},
      {"two.ifc", "ISO-10303-21;\nFILE_SCHEMA((),('IFC2X3'));\nDATA;\n"},
  };
  for (const auto& [name, text] : kCases) {
    const std::string path = Write(name, text);
    const auto s = internal::PrecheckIfc(path);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << name;
    EXPECT_NE(s.message().find("FILE_SCHEMA names no schema"), std::string::npos) << s;
    EXPECT_EQ(LoadMesh(path).status().code(), absl::StatusCode::kInvalidArgument) << name;
  }
}

TEST(IfcPrecheck, NamedSchemasAndTheDataSectionAreLeftToTheImporter) {
  EXPECT_TRUE(internal::PrecheckIfc(Write("ok.ifc",
                                          "ISO-10303-21;\nHEADER;\n"
                                          "FILE_SCHEMA(('IFC2X3'));\nENDSEC;\nDATA;\n"
                                          "#1=FILE_SCHEMA(());\nENDSEC;\n"))
                  .ok());
  EXPECT_TRUE(
      internal::PrecheckIfc(testing_util::DataPath("models/duplex_apartment/Duplex_A_20110907.ifc"))
          .ok());
}

}  // namespace
}  // namespace covplan
