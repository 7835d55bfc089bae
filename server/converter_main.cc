// covplan-convert: the server's converter, one model per run. The server runs it as a child
// process under limits (server/model_manager.h): the third-party importers it runs crash, hang
// or allocate without end on some files, and only this process ends then.
//
//   covplan-convert MODEL --params PARAMS.json --cache DIR
//                   [--max-triangles N] [--max-target-points N]
//
// Converts MODEL (or finds its bundle in the cache DIR) and prints the bundle's manifest as JSON
// on stdout. Exit 0 then; else exit 1 with "covplan-convert: error: <message>" on stderr, where
// the message names the model by its path as given.
#include <google/protobuf/util/json_util.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <new>
#include <string>

#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/util/file_io.h"

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "covplan-convert: error: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"covplan-convert: converts one model into a bundle (the server's converter)"};
  std::string model, params_file, cache;
  covplan::ConversionLimits limits;
  app.add_option("model", model, "the model file")->required();
  app.add_option("--params", params_file, "ConversionParams as JSON")->required();
  app.add_option("--cache", cache, "the bundle cache folder")->required();
  app.add_option("--max-triangles", limits.max_triangles, "refuse models with more (0: any)");
  app.add_option("--max-target-points", limits.max_target_points,
                 "refuse models with more target points (0: any)");
  std::string model_sha256;
  app.add_option("--model-sha256", model_sha256,
                 "the model file's sha256 (hex) as the caller computed it: not read again for it")
      ->check([](const std::string& s) {
        return s.size() == 64 && s.find_first_not_of("0123456789abcdef") == std::string::npos
                   ? ""
                   : "64 lower-case hex digits";
      });
  CLI11_PARSE(app, argc, argv);

  auto text = covplan::ReadFile(params_file);
  if (!text.ok()) return Fail(std::string(text.status().message()));
  covplan::v1::ConversionParams params;
  if (!google::protobuf::util::JsonStringToMessage(*text, &params).ok()) {
    return Fail("--params " + params_file + " is not a ConversionParams JSON file");
  }
  if (auto s = covplan::ValidateRobotProfile(params.robot()); !s.ok()) {
    return Fail(std::string(s.message()));
  }
  covplan::Context ctx;
  try {
    auto cached = covplan::LoadOrConvert(model, params, cache, ctx, limits, model_sha256);
    if (!cached.ok()) return Fail(std::string(cached.status().message()));
    std::printf("%s\n", covplan::ManifestJson(cached->bundle.manifest).c_str());
  } catch (const std::bad_alloc&) {
    // Past the memory limit the server set (--conversion-memory-bytes): its reason names it.
    return Fail("out of memory (std::bad_alloc)");
  }
  return 0;
}
