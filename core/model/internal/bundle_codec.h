// The binary files of a ModelBundle (mesh.bin, targets.bin, occupancy.bt), written and read
// here; bundle_store.cc puts them in a folder with checksums. The decoders are the code that
// reads bytes from disk, so they check every count and index against the bytes they have and
// return DataLoss instead of trusting them (fuzzed by fuzz/bundle_codec_fuzzer.cc).
#ifndef COVPLAN_CORE_MODEL_INTERNAL_BUNDLE_CODEC_H_
#define COVPLAN_CORE_MODEL_INTERNAL_BUNDLE_CODEC_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"

namespace octomap {
class OcTree;
}

namespace covplan::internal {

std::string SerializeMesh(const TriangleMesh& mesh);
absl::Status DeserializeMesh(const std::string& bytes, TriangleMesh& mesh);

// targets.bin: the targets, the storeys and the target element names of a bundle.
std::string SerializeTargets(const ModelBundle& bundle);
absl::Status DeserializeTargets(const std::string& bytes, ModelBundle& bundle);

std::string SerializeOctree(const octomap::OcTree& tree);
absl::StatusOr<std::unique_ptr<octomap::OcTree>> DeserializeOctree(const std::string& bytes);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_BUNDLE_CODEC_H_
