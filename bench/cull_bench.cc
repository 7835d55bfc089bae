// cull_bench: the reward stage with the occlusion cull (VisibilityOptions::cull_samples)
// against the exact chain, as a Markdown table (docs/benchmarks.md, "Occlusion cull").
//
//   covplan_cull_bench [--cache-dir DIR] [--samples 16] [--margin 1.2] [--only NAME]
//
// (the defaults are VisibilityOptions'.)
//
// Per building: the reward stage's seconds and rays (exact traces plus the cull's samples) for
// both, the visible pairs the cull lost, and the default selection (greedy, coverage target
// 0.99) made from each, judged on the exact visible sets: stops, and coverage of what the
// candidates see exactly. Robot spot, sensor vlp16, default candidates.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_buildings.h"
#include "core/model/building_generator.h"
#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"
#include "core/viewpoints/cover_instance.h"
#include "core/viewpoints/set_cover.h"
#include "core/viewpoints/visibility.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Run {
  double seconds = 0;
  uint64_t rays = 0, pairs = 0, culled = 0;
  covplan::VisibilitySets visible;
};

// Coverage of `chosen` on `visible` as a share of what any candidate sees there, %.
double CoverageOn(const covplan::VisibilitySets& visible, const std::vector<uint32_t>& chosen,
                  size_t targets) {
  const covplan::CoverInstance in = covplan::BuildCoverInstance(visible, targets);
  if (in.observable_weight == 0) return 0;
  return 100.0 * static_cast<double>(covplan::CoveredWeight(in, chosen)) /
         static_cast<double>(in.observable_weight);
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string cache = (fs::temp_directory_path() / "covplan_cull_bench").string();
  int samples = covplan::VisibilityOptions{}.cull_samples;
  double margin_m = covplan::VisibilityOptions{}.cull_margin_m;
  std::string only;
  if (!covplan::bench::ParseFlags(
          argc, argv,
          {{"--cache-dir", [&](const std::string& v) { cache = v; }},
           {"--samples", [&](const std::string& v) { samples = std::atoi(v.c_str()); }},
           {"--margin", [&](const std::string& v) { margin_m = std::atof(v.c_str()); }},
           {"--only", [&](const std::string& v) { only = v; }}})) {
    return 2;
  }
  fs::create_directories(cache);
  const std::string storeys5 = cache + "/storeys5_50x30.obj";
  if (!fs::exists(storeys5)) {
    covplan::StoreyBuildingOptions o;
    o.storeys = 5;
    o.width_m = 50;
    o.depth_m = 30;
    if (auto st = covplan::WriteObj(covplan::GenerateStoreyBuilding(o), storeys5); !st.ok()) {
      std::fprintf(stderr, "%s\n", std::string(st.message()).c_str());
      return 1;
    }
  }
  std::vector<covplan::bench::BenchBuilding> buildings = covplan::bench::BenchmarkBuildings();
  buildings.push_back({"generated, 5 storeys 50 × 30 m", storeys5});
  std::printf(
      "cull samples %d, margin %.2f m; robot spot, sensor vlp16, default candidates; selection "
      "greedy at 0.99, judged on the exact visible sets\n\n"
      "| building | chain | reward s | rays | visible pairs | pairs lost | stops | coverage of "
      "exact %% |\n|---|---|---|---|---|---|---|---|\n",
      samples, margin_m);
  for (const auto& [name, model] : buildings) {
    if (!only.empty() && std::string(name).find(only) == std::string::npos) continue;
    if (!fs::exists(model)) {
      std::printf("| %s | missing: %s |\n", name, model.c_str());
      continue;
    }
    covplan::v1::ConversionParams params;
    *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
    covplan::Context ctx;
    auto cached = covplan::LoadOrConvert(model, params, cache, ctx);
    if (!cached.ok()) {
      std::fprintf(stderr, "%s: %s\n", name, std::string(cached.status().message()).c_str());
      return 1;
    }
    const size_t targets = cached->bundle.targets.size();
    Run runs[2];
    for (int k = 0; k < 2; ++k) {
      covplan::PlanRequest request;
      request.viewpoints.sensor = *covplan::LoadSensorProfile("vlp16");
      request.viewpoints.visibility.cull_samples = k == 0 ? 0 : samples;  // 0: exact
      request.viewpoints.visibility.cull_margin_m = static_cast<float>(margin_m);
      covplan::Context c;
      const auto t0 = Clock::now();
      auto r = covplan::ComputeRewardsOnly(cached->bundle, request.viewpoints, c);
      if (!r.ok()) {
        std::fprintf(stderr, "%s: %s\n", name, std::string(r.status().message()).c_str());
        return 1;
      }
      runs[k].seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      const auto& st = r->rewards.stats;
      const int e = static_cast<int>(covplan::Check::kOcclusionEmbree);
      runs[k].rays = st.tested[e] + st.cull_rays;
      runs[k].culled = st.culled;
      for (const auto& v : r->rewards.visible) runs[k].pairs += v.size();
      runs[k].visible = std::move(r->rewards.visible);
    }
    for (int k = 0; k < 2; ++k) {
      covplan::SelectionOptions so;
      so.coverage_target = 0.99;
      covplan::Context c;
      auto sel = covplan::SelectViewpoints(runs[k].visible, targets, so, c);
      if (!sel.ok()) {
        std::fprintf(stderr, "%s: %s\n", name, std::string(sel.status().message()).c_str());
        return 1;
      }
      std::printf("| %s | %s | %.1f | %.1f M | %.1f M | %.3f %% | %zu | %.2f |\n", name,
                  k == 0 ? "exact" : "cull", runs[k].seconds, runs[k].rays / 1e6,
                  runs[k].pairs / 1e6,
                  100.0 * (1.0 - static_cast<double>(runs[k].pairs) /
                                     static_cast<double>(std::max<uint64_t>(runs[0].pairs, 1))),
                  sel->chosen.size(), CoverageOn(runs[0].visible, sel->chosen, targets));
      std::fflush(stdout);
    }
  }
  return 0;
}
