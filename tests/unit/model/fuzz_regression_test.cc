// Every input of the bundle decoders' regression corpus (tests/data/fuzz/bundle_codec/: the
// first byte picks the decoder, as in fuzz/bundle_codec_fuzzer.cc): each is a corrupt file,
// and its decoder must say so (DataLoss), never crash (under the sanitizer build: never show
// undefined behaviour either). The model inputs of the importer targets go through the server's
// converter sandbox instead (tests/integration/malformed_requests_test.cc).
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/model/distance_field.h"
#include "core/model/internal/bundle_codec.h"
#include "core/model/navmesh.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;

absl::Status Decode(uint8_t decoder, const std::string& bytes) {
  switch (decoder % 5) {
    case 0: {
      TriangleMesh mesh;
      return internal::DeserializeMesh(bytes, mesh);
    }
    case 1: {
      ModelBundle bundle;
      return internal::DeserializeTargets(bytes, bundle);
    }
    case 2:
      return internal::DeserializeOctree(bytes).status();
    case 3:
      return DistanceField::Deserialize(bytes).status();
    default:
      return NavMesh::Deserialize(bytes).status();
  }
}

TEST(FuzzRegression, BundleFilesFoundByTheFuzzerAreRefusedAsCorrupt) {
  const fs::path dir = fs::path(COVPLAN_SOURCE_TEST_DATA_DIR) / "fuzz" / "bundle_codec";
  int inputs = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes(std::istreambuf_iterator<char>(in), {});
    ASSERT_FALSE(bytes.empty()) << entry.path();
    const absl::Status s = Decode(static_cast<uint8_t>(bytes[0]), bytes.substr(1));
    EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss) << entry.path() << ": " << s;
    ++inputs;
  }
  EXPECT_GE(inputs, 2);
}

}  // namespace
}  // namespace covplan
