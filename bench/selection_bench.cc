// selection_bench: the viewpoint selectors at one coverage target on the benchmark buildings,
// as a Markdown table (docs/benchmarks.md, "Viewpoint selection").
//
//   covplan_selection_bench [--cache-dir DIR] [--coverage 0.99] [--mip-time-limit 30]
//                           [--spacing 0.6,0.4] [--only NAME] [--log 1]
//                           [--rows greedy,grid,mip,mission5,mission120] [--search-work N]
//                           [--save-visible PREFIX]
//
// Per building and candidate spacing, the reward stage runs once and each selector plans from
// it: today's default (greedy, min reward 100, topped up to the coverage target), mip on the
// base grid alone, and mip with its candidate refinement (candidate_refinement.h). Per
// row: stops, the certified lower bound (mip), the gap, route length, coverage of what the robot
// can see, the selection's seconds, and the mission time (route / robot speed + stops × scan
// time) for a 360° camera (5 s per stop) and a terrestrial laser scan (120 s per stop), at
// 1 m/s. The mip rows come with the stop-count objective and with the mission-time objective
// at each scan time (mission_time.h).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/str_split.h"
#include "bench/bench_buildings.h"
#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"

namespace {

using Clock = std::chrono::steady_clock;

double Stage(const covplan::v1::Plan& plan, const std::string& name) {
  for (const auto& s : plan.metrics().stage_seconds()) {
    if (s.stage() == name) return s.seconds();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string cache = (fs::temp_directory_path() / "covplan_selection_bench").string();
  double coverage = 0.99, time_limit_s = 30, speed_mps = 1.0;
  std::vector<double> spacings = {0.6, 0.4};
  std::string only;
  std::vector<std::string> rows_wanted;  // --rows greedy,mip: only the rows of these keys
  uint64_t search_work = 0;  // --search-work N list entries (0: SelectionOptions' default)
  // --save-visible PREFIX: each reward stage's visible sets to PREFIX-<spacing>.bin (uint32
  // little-endian: targets, candidates, then per candidate its count and target ids), the
  // selection's input for solver experiments.
  std::string save_visible;
  bool log = false;  // --log 1: the plan stages' log lines on stderr
  using Value = const std::string&;
  if (!covplan::bench::ParseFlags(
          argc, argv,
          {{"--cache-dir", [&](Value v) { cache = v; }},
           {"--coverage", [&](Value v) { coverage = std::atof(v.c_str()); }},
           {"--mip-time-limit", [&](Value v) { time_limit_s = std::atof(v.c_str()); }},
           {"--search-work", [&](Value v) { search_work = std::strtoull(v.c_str(), nullptr, 10); }},
           {"--save-visible", [&](Value v) { save_visible = v; }},
           {"--rows",
            [&](Value v) {
              for (auto r : absl::StrSplit(v, ',')) rows_wanted.emplace_back(r);
            }},
           {"--log", [&](Value v) { log = v == "1" || v == "on"; }},
           {"--only", [&](Value v) { only = v; }},
           {"--spacing", [&](Value v) {
              spacings.clear();
              for (auto x : absl::StrSplit(v, ','))
                spacings.push_back(std::atof(std::string(x).c_str()));
            }}})) {
    return 2;
  }
  const std::vector<covplan::bench::BenchBuilding> buildings = covplan::bench::BenchmarkBuildings();
  std::printf(
      "coverage target %.2f, mip time limit %g s, sensor vlp16, robot spot at %.1f m/s\n\n"
      "| building | spacing m | candidates | selector, objective | stops | lower bound | gap | "
      "route m | "
      "coverage %% | selection s | mission at 5 s/stop | mission at 120 s/stop |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n",
      coverage, time_limit_s, speed_mps);
  for (const auto& b : buildings) {
    if (!only.empty() && std::string(b.name).find(only) == std::string::npos) continue;
    if (!fs::exists(b.model)) {
      std::printf("| %s | missing: %s |\n", b.name, b.model.c_str());
      continue;
    }
    covplan::v1::ConversionParams params;
    *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
    covplan::Context ctx;
    auto cached = covplan::LoadOrConvert(b.model, params, cache, ctx);
    if (!cached.ok()) {
      std::fprintf(stderr, "%s: %s\n", b.name, std::string(cached.status().message()).c_str());
      return 1;
    }
    for (double spacing : spacings) {
      covplan::PlanRequest request;
      request.viewpoints.sensor = *covplan::LoadSensorProfile("vlp16");
      request.viewpoints.candidates.spacing_m = spacing;
      request.viewpoints.selection.coverage_target = coverage;
      request.viewpoints.selection.mip_time_limit_s = time_limit_s;
      if (search_work > 0) {
        request.viewpoints.selection.search_work = search_work;
      }
      covplan::Context reward_ctx;
      auto rewards = covplan::ComputeRewardsOnly(cached->bundle, request.viewpoints, reward_ctx);
      if (!rewards.ok()) {
        std::fprintf(stderr, "%s: %s\n", b.name, std::string(rewards.status().message()).c_str());
        return 1;
      }
      if (!save_visible.empty()) {
        const std::string path = save_visible + "-" + std::to_string(spacing).substr(0, 3) + ".bin";
        std::FILE* f = std::fopen(path.c_str(), "wb");
        if (f == nullptr) {
          std::fprintf(stderr, "cannot write %s\n", path.c_str());
          return 1;
        }
        const auto& visible = rewards->rewards.visible;
        const uint32_t header[2] = {static_cast<uint32_t>(cached->bundle.targets.size()),
                                    static_cast<uint32_t>(visible.size())};
        std::fwrite(header, sizeof(uint32_t), 2, f);
        for (const auto& v : visible) {
          const uint32_t n = static_cast<uint32_t>(v.size());
          std::fwrite(&n, sizeof n, 1, f);
          const std::vector<uint32_t> ids = v.ToVector();
          std::fwrite(ids.data(), sizeof(uint32_t), ids.size(), f);
        }
        std::fclose(f);
      }
      struct Row {
        covplan::Selector selector;
        covplan::Objective objective;
        double scan_time_s;
        int refinement_rounds;  // -1: the default
        const char* label;
        const char* key;  // for --rows
      };
      const Row rows[] = {
          {covplan::Selector::kGreedy, covplan::Objective::kStops, 0, -1, "greedy", "greedy"},
          {covplan::Selector::kMip, covplan::Objective::kStops, 0, 0, "mip, grid only", "grid"},
          {covplan::Selector::kMip, covplan::Objective::kStops, 0, -1, "mip", "mip"},
          {covplan::Selector::kMip, covplan::Objective::kMissionTime, 5, -1, "mip, mission 5 s",
           "mission5"},
          {covplan::Selector::kMip, covplan::Objective::kMissionTime, 120, -1, "mip, mission 120 s",
           "mission120"},
      };
      for (const Row& row : rows) {
        if (!rows_wanted.empty() &&
            std::find(rows_wanted.begin(), rows_wanted.end(), row.key) == rows_wanted.end()) {
          continue;
        }
        covplan::PlanRequest r = request;
        r.viewpoints.selection.selector = row.selector;
        if (row.refinement_rounds >= 0) r.viewpoints.refinement.rounds = row.refinement_rounds;
        r.objective = row.objective;
        r.scan_time_s = row.scan_time_s;
        r.speed_mps = speed_mps;
        covplan::Context c(
            [&](covplan::LogLevel, std::string_view m) {
              if (log) std::fprintf(stderr, "  [%s] %.*s\n", row.label, int(m.size()), m.data());
            },
            nullptr);
        auto plan = covplan::BuildPlanFromRewards(cached->bundle, r, *rewards, c);
        if (!plan.ok()) {
          std::fprintf(stderr, "%s: %s\n", b.name, std::string(plan.status().message()).c_str());
          return 1;
        }
        const auto& m = plan->plan.metrics();
        const double route_s = m.path_length_m() / speed_mps;
        std::string bound = "-", gap = "-";
        if (m.viewpoint_lower_bound() > 0) {
          bound = std::to_string(m.viewpoint_lower_bound());
          const double g =
              100.0 * (m.viewpoint_count() - m.viewpoint_lower_bound()) / m.viewpoint_lower_bound();
          char text[32];
          std::snprintf(text, sizeof text, "%.1f %%%s", g,
                        m.viewpoint_count_optimal() ? " (optimal)" : "");
          gap = text;
        }
        std::printf(
            "| %s | %.1f | %u | %s | %u | %s | %s | %.1f | %.2f | %.1f | %.0f s | %.0f s |\n",
            b.name, spacing, m.candidate_count(), row.label, m.viewpoint_count(), bound.c_str(),
            gap.c_str(), m.path_length_m(), 100 * m.observable_coverage_ratio(),
            Stage(plan->plan, "selection"), route_s + 5.0 * m.viewpoint_count(),
            route_s + 120.0 * m.viewpoint_count());
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
