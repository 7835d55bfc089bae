// paper_scenarios: the paper's two scenarios, stage by stage, beside its published numbers
// (Becker, Oehler, von Stryk, SSRR 2022, §IV-D: one thread of an i7-8565U).
//
//   covplan_paper_scenarios [--cache-dir DIR]
//
// Scenario A: the bundled artificial building (paper: 183 m², 62 viewpoints, 155.9 m).
// Scenario B: the Willow Garage office floor (2,200 m²; the paper's real floor was 1,365 m²,
// 111 viewpoints, 456.3 m). For each: a cold run (conversion + plan), a run from the cached
// bundle (load + plan), and the route length and order time of ils versus mst_sa.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Paper {
  double prior, candidates, reward, selection, tsp_costs, tsp_order, total;
  int viewpoints;
  double path_m;
};

struct Scenario {
  const char* name;
  std::string model;
  std::optional<Eigen::Vector3f> start;
  Paper paper;
};

double Stage(const covplan::v1::Plan& plan, const std::string& name) {
  for (const auto& s : plan.metrics().stage_seconds()) {
    if (s.stage() == name) return s.seconds();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string cache = (fs::temp_directory_path() / "covplan_paper_scenarios").string();
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--cache-dir") cache = argv[++i];
  }
  const std::string data = covplan::DataDir();
  // Third-party buildings are read where they are kept, never copied into the repository.
  const char* shared_env = std::getenv("COVPLAN_SHARED_MODELS");
  const std::string shared =
      shared_env != nullptr && *shared_env != '\0' ? shared_env : COVPLAN_SHARED_MODELS_DIR;
  const Scenario scenarios[] = {
      {"artificial",
       data + "/artificial_building.obj",
       Eigen::Vector3f(1.5f, 1.5f, 0),
       {71.7, 0.2, 43.8, 1.8, 107.0, 19.7, 249.4, 62, 155.9}},
      {"willow_office",
       shared + "/willowgarage_office/willowgarage_visual.ply",
       std::nullopt,
       {396.1, 0.3, 75.3, 7.7, 355.9, 25.4, 877.2, 111, 456.3}},
  };
  for (const auto& sc : scenarios) {
    covplan::v1::ConversionParams params;
    *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
    covplan::PlanRequest request;
    request.viewpoints.sensor = *covplan::LoadSensorProfile("vlp16");
    request.viewpoints.start = sc.start;

    // Cold: convert, then plan.
    fs::remove_all(cache);
    covplan::Context cold;
    auto t0 = Clock::now();
    auto cached = covplan::LoadOrConvert(sc.model, params, cache, cold);
    if (!cached.ok()) {
      std::fprintf(stderr, "%s: %s\n", sc.name, std::string(cached.status().message()).c_str());
      return 1;
    }
    const double prior = Since(t0);
    auto plan = covplan::BuildPlan(cached->bundle, request, cold);
    if (!plan.ok()) {
      std::fprintf(stderr, "%s: %s\n", sc.name, std::string(plan.status().message()).c_str());
      return 1;
    }
    const double cold_total = Since(t0);
    // Warm: load the cached bundle, then plan.
    covplan::Context warm;
    t0 = Clock::now();
    auto again = covplan::LoadOrConvert(sc.model, params, cache, warm);
    const double load = Since(t0);
    auto plan2 = covplan::BuildPlan(again->bundle, request, warm);
    const double warm_total = Since(t0);

    const auto& p = plan->plan;
    std::printf(
        "\n%s (%s): %d viewpoints, %.1f m, coverage %.1f %% (%.1f %% of what any "
        "candidate sees), %u candidates\n",
        sc.name, fs::path(sc.model).filename().c_str(), p.viewpoints_size(),
        p.metrics().path_length_m(), 100 * p.metrics().coverage_ratio(),
        100.0 * p.metrics().covered_target_count() /
            (p.metrics().target_point_count() - p.metrics().unseen_target_count()),
        p.metrics().candidate_count());
    std::printf("  %-22s %10s %10s\n", "stage [s]", "covplan", "paper");
    const std::pair<const char*, std::pair<double, double>> rows[] = {
        {"prior info", {prior, sc.paper.prior}},
        {"candidates", {Stage(p, "candidates"), sc.paper.candidates}},
        {"reward", {Stage(p, "reward"), sc.paper.reward}},
        {"selection", {Stage(p, "selection"), sc.paper.selection}},
        {"tsp costs", {Stage(p, "tsp_costs"), sc.paper.tsp_costs}},
        {"tsp order", {Stage(p, "tsp_order"), sc.paper.tsp_order}},
        {"route", {Stage(p, "route"), 0}},
        {"total (cold)", {cold_total, sc.paper.total}},
        {"total (cached bundle)", {warm_total, 0}},
        {"  of which bundle load", {load, 0}},
    };
    for (const auto& [name, v] : rows) {
      if (v.second > 0) {
        std::printf("  %-22s %10.2f %10.1f\n", name, v.first, v.second);
      } else {
        std::printf("  %-22s %10.2f %10s\n", name, v.first, "-");
      }
    }
    std::printf("  %-22s %10d %10d\n", "viewpoints", p.viewpoints_size(), sc.paper.viewpoints);
    std::printf("  %-22s %10.1f %10.1f\n", "path length [m]", p.metrics().path_length_m(),
                sc.paper.path_m);
    for (covplan::TspSolver solver : {covplan::TspSolver::kIls, covplan::TspSolver::kMstSa}) {
      covplan::PlanRequest r = request;
      r.tsp.solver = solver;
      covplan::Context c;
      auto s = covplan::BuildPlan(again->bundle, r, c);
      if (!s.ok()) return 1;
      std::printf("  tsp %-7s route %7.1f m, order %6.3f s\n", covplan::TspSolverName(solver),
                  s->plan.metrics().path_length_m(), Stage(s->plan, "tsp_order"));
    }
    std::fflush(stdout);
  }
  fs::remove_all(cache);
  return 0;
}
