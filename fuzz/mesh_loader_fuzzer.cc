// libFuzzer target: the model importer (paper §III-A's input) on arbitrary bytes of one format.
// Built once per format with COVPLAN_FUZZ_EXTENSION ("obj", "ply", ...): assimp picks its reader
// by the file extension, so each format is its own target. The bytes go to a file in /dev/shm
// (assimp reads files), then through LoadMesh and ValidateAndClean, the code every upload runs.
// A bad file must come back as a Status; any crash, leak or undefined behaviour is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "core/model/mesh_loader.h"
#include "core/model/mesh_validate.h"

#ifndef COVPLAN_FUZZ_EXTENSION
#error "COVPLAN_FUZZ_EXTENSION must name the format, e.g. obj"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path =
      "/dev/shm/covplan-fuzz-" + std::to_string(::getpid()) + "." COVPLAN_FUZZ_EXTENSION;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  auto mesh = covplan::LoadMesh(path);
  if (mesh.ok()) (void)covplan::ValidateAndClean(covplan::ValidateOptions(), *mesh, nullptr);
  return 0;
}
