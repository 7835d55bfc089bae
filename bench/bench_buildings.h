// What the scenario benches share: the four benchmark buildings (docs/benchmarks.md) and
// "--flag value" parsing.
#ifndef COVPLAN_BENCH_BENCH_BUILDINGS_H_
#define COVPLAN_BENCH_BENCH_BUILDINGS_H_

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/model/profile_loader.h"

namespace covplan::bench {

struct BenchBuilding {
  const char* name;
  std::string model;  // path; a shared model may be missing (the bench then says so)
};

// ../shared/models, or $COVPLAN_SHARED_MODELS.
inline std::string SharedModelsDir() {
  const char* env = std::getenv("COVPLAN_SHARED_MODELS");
  return env != nullptr && *env != '\0' ? env : COVPLAN_SHARED_MODELS_DIR;
}

// The artificial building (generated, data/), the duplex without doors, the small house and the
// Willow Garage office (third-party, ../shared/models).
inline std::vector<BenchBuilding> BenchmarkBuildings() {
  const std::string shared = SharedModelsDir();
  return {
      {"artificial (183 m²)", DataDir() + "/artificial_building.obj"},
      {"duplex, no doors", shared + "/duplex_apartment/duplex_apartment_nodoors.ply"},
      {"small house", shared + "/aws_small_house/aws_small_house_visual.ply"},
      {"Willow Garage office", shared + "/willowgarage_office/willowgarage_visual.ply"},
  };
}

// Calls the handler of each "--flag value" pair; false (and a message) for an unknown flag.
inline bool ParseFlags(int argc, char** argv,
                       const std::map<std::string, std::function<void(const std::string&)>>& on) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const auto it = on.find(argv[i]);
    if (it == on.end()) {
      std::fprintf(stderr, "unknown flag %s\n", argv[i]);
      return false;
    }
    it->second(argv[i + 1]);
  }
  return true;
}

}  // namespace covplan::bench

#endif  // COVPLAN_BENCH_BENCH_BUILDINGS_H_
