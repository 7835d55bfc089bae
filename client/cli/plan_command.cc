// `covplan plan MODEL`: the whole planner (paper §III) from a mesh in one command: the model
// stage (cached), viewpoints, path costs, waypoint order, route. Writes plan.json (the Plan
// message, docs/plan-json.md), route.ply, plan_storey_N.png, uncovered.ply,
// elements.json and elements.csv, and prints a summary; exit code 1 with a message on bad input.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "absl/strings/str_format.h"
#include "client/cli/commands.h"
#include "client/cli/model_flags.h"
#include "client/cli/progress_printer.h"
#include "client/cli/viewpoint_flags.h"
#include "core/plan/plan_builder.h"
#include "core/plan/plan_export.h"
#include "core/plan/plan_map.h"
#include "core/plan/plan_options.h"
#include "core/util/file_io.h"
#include "core/util/stages.h"

namespace covplan::cli {
namespace {

namespace fs = std::filesystem;

// "6  (the fewest possible on these candidates)" or "(at most 1 more than the fewest ...)".
std::string ViewpointCountLine(const v1::Plan& plan) {
  const v1::PlanMetrics& m = plan.metrics();
  std::string line = std::to_string(m.viewpoint_count());
  if (m.viewpoint_count_optimal()) {
    line += "  (the fewest possible on these candidates at this coverage)";
  } else if (m.viewpoint_lower_bound() > 0) {
    line += "  (at most " + std::to_string(m.viewpoint_count() - m.viewpoint_lower_bound()) +
            " more than the fewest possible on these candidates at this coverage)";
  } else if (plan.request().selector() != "mip") {
    // The greedy selectors: those that met the minimum reward, and those the coverage target
    // added; no bound is computed.
    int at_min = 0;
    for (const auto& v : plan.viewpoints()) at_min += v.reward() >= plan.request().min_reward();
    line += absl::StrFormat("  (%d at min reward %u", at_min, plan.request().min_reward());
    if (at_min < plan.viewpoints_size()) {
      line += absl::StrFormat(", %d added to reach the coverage target",
                              plan.viewpoints_size() - at_min);
    }
    line += "; no bound: --selector mip gives the fewest, with one)";
  }
  return line;
}

// Seconds per stage beside the paper's (Becker et al. 2022, Table II, artificial model).
void PrintSummary(const v1::Plan& plan, const CachedBundle& cached, const std::string& out) {
  const auto& m = plan.metrics();
  std::printf("\ncovplan plan: %s  (bundle %s)\n", cached.bundle.manifest.source_file().c_str(),
              cached.cache_hit ? "from cache" : "converted");
  const bool mip = plan.request().selector() == "mip";
  // A minimum reward is the greedy selectors' rule; mip covers the coverage target instead.
  const std::string rule =
      mip ? absl::StrFormat("coverage target %.2f", plan.request().coverage_target())
          : absl::StrFormat("min reward %u", plan.request().min_reward());
  std::printf("  %-22s %s, sensor %s, selector %s, %s, tsp %s, seed %llu\n", "request",
              plan.request().robot().c_str(), plan.request().sensor().c_str(),
              plan.request().selector().c_str(), rule.c_str(), plan.request().tsp().c_str(),
              static_cast<unsigned long long>(plan.request().seed()));
  std::printf("  %-22s (%.2f, %.2f, %.2f)%s\n", "start", plan.start().x(), plan.start().y(),
              plan.start().z(),
              plan.request().start_defaulted() ? "  (no --start given: chosen automatically)" : "");
  std::printf("  %-22s %u\n", "candidates", m.candidate_count());
  std::printf("  %-22s %s\n", "viewpoints", ViewpointCountLine(plan).c_str());
  const v1::CoverageReport& c = plan.coverage();
  std::printf("  %-22s %.2f %% of what the robot can see (%u of %u observable targets)\n",
              "coverage", 100 * m.observable_coverage_ratio(), m.covered_target_count(),
              m.observable_target_count());
  // Observable but uncovered: under mip, what the coverage target leaves; under greedy, what only
  // candidates below the minimum reward see (coverage.below_min_reward either way).
  std::printf(
      "  %-22s %u targets, %.0f m²: covered %.0f m², %s %.0f m², only in unreachable parts "
      "%.0f m², seen from no floor %.0f m² (exterior faces, slab undersides, closed voids); "
      "all targets: %.2f %% covered\n",
      "target", c.target_count(), c.target_area_m2(), c.covered().area_m2(),
      mip ? "seen but left to the coverage target" : "below min reward",
      c.below_min_reward().area_m2(), c.in_unreachable_parts().area_m2(),
      c.not_observable().area_m2(), 100 * m.coverage_ratio());
  for (const auto& s : c.storeys()) {
    std::printf(
        "    %-20s %.2f m: %5.1f %% of its observable target covered, %.0f of %.0f m² "
        "walkable reached\n",
        s.name().c_str(), s.elevation_m(),
        s.observable_count() == 0 ? 0.0 : 100.0 * s.covered_count() / s.observable_count(),
        s.reachable_area_m2(), s.walkable_area_m2());
  }
  std::printf("  %-22s %.1f m\n", "path length", m.path_length_m());
  std::printf("  %-22s %.0f s  (%.1f m at %.2f m/s + %u stops x %.0f s; objective %s)\n",
              "mission time", m.mission_time_s(), m.path_length_m(), plan.request().speed_mps(),
              m.viewpoint_count(), plan.request().scan_time_s(),
              plan.request().objective().c_str());
  std::printf("  seconds per stage:\n");
  double total = 0;
  for (const auto& t : cached.bundle.manifest.timings()) total += t.seconds();
  std::printf("    %-20s %8.2f%s\n", "model (prior info)", cached.cache_hit ? 0.0 : total,
              cached.cache_hit ? "  (cached bundle)" : "");
  for (const auto& t : m.stage_seconds()) {
    if (stages::IsModelStage(t.stage())) continue;
    std::printf("    %-20s %8.2f\n", t.stage().c_str(), t.seconds());
  }
  for (const auto& w : plan.warnings()) std::printf("  warning: %s\n", w.c_str());
  std::printf("  output  %s\n", out.c_str());
}

}  // namespace

Runner AddPlanCommand(flags::Command app) {
  struct Options {
    std::string out, project = "local", request_id;
    ServerFlags server;
    bool json = false, quiet = false, no_png = false;
  };
  auto model = AddModelFlags(app);
  auto flags = AddViewpointFlags(app, /*with_route=*/true);
  auto o = std::make_shared<Options>();
  app.Option("--project", o->project, "project id written into plan.json").ShowDefault();
  AddServerFlags(app, o->server, /*required=*/false,
                 "plan on a covplan-server (host:port); MODEL is then the model's name, "
                 "projects/P/models/M, as `covplan upload` printed it");
  app.Option("--request-id", o->request_id, "remote: makes a retried submission idempotent");
  app.Option("--out,-o", o->out, "output folder (default: covplan-out/<model name>)");
  app.Flag("--json", o->json, "print plan.json on stdout instead of the summary");
  app.Flag("--quiet,-q", o->quiet, "no progress output");
  app.Flag("--no-png", o->no_png, "do not write the storey PNGs");

  return [model, flags, o]() {
    ProgressPrinter printer(o->quiet || o->json);
    Context ctx = printer.MakeContext();
    auto options = ToPlanOptions(*flags);
    if (!options.ok()) return Fail(std::string(options.status().message()));
    if (!o->server.address.empty())
      return RunRemotePlan(o->server, model->model, *options, o->request_id, o->out, o->json,
                           o->quiet);
    auto cached = LoadModel(*model, ctx);
    if (!cached.ok()) return Fail(std::string(cached.status().message()));
    const ModelBundle& bundle = cached->bundle;
    auto request = ToPlanRequest(*options, bundle);
    if (!request.ok()) return Fail(std::string(request.status().message()));
    request->project_id = o->project;
    if (auto s = CheckLocalPlanSize(*flags, *request, bundle); !s.ok()) {
      return Fail(std::string(s.message()));
    }
    if (!request->viewpoints.start) {
      ctx.Log(LogLevel::kInfo, "no --start given: using the centre of the largest walkable region");
    }
    auto result = BuildPlan(bundle, *request, ctx);
    if (!result.ok()) return Fail(std::string(result.status().message()));
    const v1::Plan& plan = result->plan;

    const std::string out = o->out.empty()
                                ? (fs::path("covplan-out") / fs::path(model->model).stem()).string()
                                : o->out;
    const auto files = PlanFiles(bundle, *result, !o->no_png);
    if (const int rc = WritePlanFiles(out, files); rc != 0) return rc;
    const std::string& json = files.front().second;  // plan.json comes first
    std::fflush(stderr);
    if (o->json) {
      std::printf("%s\n", json.c_str());
    } else {
      PrintSummary(plan, *cached, out);
    }
    return 0;
  };
}

}  // namespace covplan::cli
