// Every input a fuzz target found a fault with (tests/data/fuzz/<target>/), run through that
// target's code again: it must come back without a crash (under the sanitizer build, without
// undefined behaviour either). The target's source is compiled in here as it is.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/model/mesh_loader.h"
#include "core/model/mesh_validate.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace covplan {
namespace {

namespace fs = std::filesystem;

TEST(FuzzRegression, BundleCodecInputsFoundByTheFuzzerDecodeSafely) {
  const fs::path dir = fs::path(COVPLAN_SOURCE_TEST_DATA_DIR) / "fuzz" / "bundle_codec";
  int inputs = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes(std::istreambuf_iterator<char>(in), {});
    EXPECT_EQ(LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()),
              0)
        << entry.path();
    ++inputs;
  }
  EXPECT_GE(inputs, 2);
}

// Model files the importer fuzz targets found a fault with (ours, or assimp's that the loader
// now guards against): they load or fail cleanly.
TEST(FuzzRegression, ModelInputsFoundByTheFuzzerLoadOrFailCleanly) {
  const fs::path dir = fs::path(COVPLAN_SOURCE_TEST_DATA_DIR) / "fuzz" / "mesh";
  int inputs = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    auto mesh = LoadMesh(entry.path().string());
    if (!mesh.ok()) {
      EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << entry.path();
    } else {
      const auto s = ValidateAndClean(ValidateOptions(), *mesh, nullptr);
      EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << entry.path() << ": " << s;
    }
    ++inputs;
  }
  EXPECT_GE(inputs, 1);
}

}  // namespace
}  // namespace covplan
