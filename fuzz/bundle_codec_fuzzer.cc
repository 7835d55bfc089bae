// libFuzzer target: the decoders of a ModelBundle's files, which read what is on disk (a
// bundle cache may hold truncated or foreign files). The first byte picks the decoder, the rest
// is the file. Each must return a Status on bad bytes, never crash or allocate without bound.
#include <octomap/OcTree.h>

#include <cstdint>
#include <string>

#include "core/model/distance_field.h"
#include "core/model/internal/bundle_codec.h"
#include "core/model/navmesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 5) {
    case 0: {
      covplan::TriangleMesh mesh;
      (void)covplan::internal::DeserializeMesh(bytes, mesh);
      break;
    }
    case 1: {
      covplan::ModelBundle bundle;
      (void)covplan::internal::DeserializeTargets(bytes, bundle);
      break;
    }
    case 2:
      (void)covplan::internal::DeserializeOctree(bytes);
      break;
    case 3:
      (void)covplan::DistanceField::Deserialize(bytes);
      break;
    case 4:
      (void)covplan::NavMesh::Deserialize(bytes);
      break;
  }
  return 0;
}
