// `covplan viewpoints MODEL`: the viewpoint stage (paper §III-B to §III-D) from the command
// line: candidates, rewards through the visibility chain, set-cover selection. Writes
// viewpoints.json (the plan.json fields start, sensor, viewpoints, metrics), viewpoints.ply
// (sensor positions) and uncovered.ply (targets no selected viewpoint sees: pink if no
// candidate sees them, orange if only candidates below the minimum reward do).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "absl/strings/str_format.h"
#include "client/cli/commands.h"
#include "client/cli/model_flags.h"
#include "client/cli/progress_printer.h"
#include "client/cli/viewpoint_flags.h"
#include "core/plan/plan_export.h"
#include "core/plan/plan_options.h"
#include "core/util/file_io.h"

namespace covplan::cli {
namespace {

namespace fs = std::filesystem;

void PrintSummary(const v1::Plan& plan, const ViewpointResult& r, const std::string& out) {
  const auto& m = plan.metrics();
  std::printf("\ncovplan viewpoints: robot '%s', sensor '%s'\n", plan.robot().c_str(),
              plan.sensor().name().c_str());
  std::printf("  %-24s (%.2f, %.2f, %.2f)%s\n", "start", plan.start().x(), plan.start().y(),
              plan.start().z(),
              r.start_defaulted ? "  (no --start: centre of the largest walkable region)" : "");
  std::printf("  %-24s %.1f m²\n", "reachable floor", r.candidates.reachable_area_m2);
  std::printf("  %-24s %u (%zu positions)\n", "candidates", m.candidate_count(),
              r.candidates.position_count);
  std::printf("  visibility checks (pairs tested -> passed):\n");
  for (const auto& c : m.checks()) {
    std::printf("    %-20s %14llu -> %14llu  (%5.1f %%)\n", c.check().c_str(),
                static_cast<unsigned long long>(c.tested()),
                static_cast<unsigned long long>(c.passed()),
                c.tested() ? 100.0 * c.passed() / c.tested() : 0.0);
  }
  std::printf("  %-24s %u\n", "viewpoints", m.viewpoint_count());
  std::printf("  %-24s %u of %u (%.2f %%)\n", "targets covered", m.covered_target_count(),
              m.target_point_count(), 100.0 * m.coverage_ratio());
  std::printf("  %-24s %u not seen by any candidate, %u only below min reward\n", "uncovered",
              m.unseen_target_count(), m.below_min_reward_target_count());
  std::printf("  reward of each viewpoint in selection order:\n    ");
  for (int i = 0; i < plan.viewpoints_size(); ++i) {
    std::printf("%u%s", plan.viewpoints(i).reward(),
                i + 1 == plan.viewpoints_size() ? "\n" : (i % 16 == 15 ? "\n    " : " "));
  }
  std::printf("  seconds per stage:\n");
  for (const auto& t : m.stage_seconds()) {
    std::printf("    %-20s %8.2f\n", t.stage().c_str(), t.seconds());
  }
  for (const auto& w : plan.warnings()) std::printf("  warning: %s\n", w.c_str());
  std::printf("  output  %s\n", out.c_str());
}

}  // namespace

Runner AddViewpointsCommand(flags::Command app) {
  struct Options {
    std::string out;
    bool json = false, quiet = false;
  };
  auto model = AddModelFlags(app);
  auto flags = AddViewpointFlags(app, /*with_route=*/false);
  auto o = std::make_shared<Options>();
  app.Option("--out,-o", o->out, "output folder (default: covplan-out/<model name>)");
  app.Flag("--json", o->json, "print viewpoints.json on stdout instead of the summary");
  app.Flag("--quiet,-q", o->quiet, "no progress output");

  return [model, flags, o]() {
    ProgressPrinter printer(o->quiet || o->json);
    Context ctx = printer.MakeContext();
    auto cached = LoadModel(*model, ctx);
    if (!cached.ok()) return Fail(std::string(cached.status().message()));
    const ModelBundle& bundle = cached->bundle;
    auto options = ToPlanOptions(*flags);
    if (!options.ok()) return Fail(std::string(options.status().message()));
    auto plan_request = ToPlanRequest(*options, bundle);
    if (!plan_request.ok()) return Fail(std::string(plan_request.status().message()));
    if (auto s = CheckLocalPlanSize(*flags, *plan_request, bundle); !s.ok()) {
      return Fail(std::string(s.message()));
    }
    const ViewpointRequest* request = &plan_request->viewpoints;
    auto result = ComputeViewpoints(bundle, *request, ctx);
    if (!result.ok()) return Fail(std::string(result.status().message()));
    v1::Plan plan = ViewpointsToPlan(bundle, request->sensor, *result, ctx);
    ToModelFrame(bundle, plan);

    const std::string out = o->out.empty()
                                ? (fs::path("covplan-out") / fs::path(model->model).stem()).string()
                                : o->out;
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) return Fail("cannot create output folder " + out + ": " + ec.message());
    const std::string json = PlanToJson(plan);
    if (auto s = WriteFileAtomic((fs::path(out) / "viewpoints.json").string(), json); !s.ok()) {
      return Fail(std::string(s.message()));
    }
    std::vector<Eigen::Vector3f> points;
    std::vector<std::array<uint8_t, 3>> colours;
    // The PLY files too are in the model frame.
    const Eigen::Vector3d offset = OriginOffset(bundle);
    auto in_model_frame = [&](const Eigen::Vector3f& p) {
      return (p.cast<double>() + offset).cast<float>();
    };
    for (uint32_t c : result->selection.chosen) {
      points.push_back(in_model_frame(result->candidates.candidates[c].sensor.position));
      colours.push_back({40, 90, 255});
    }
    if (auto s = WritePointsPly((fs::path(out) / "viewpoints.ply").string(), points, colours);
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
    points.clear();
    colours.clear();
    const std::vector<char> seen = result->rewards.visible.Seen(bundle.targets.size());
    for (size_t t = 0; t < bundle.targets.size(); ++t) {
      if (result->selection.covered_mask[t]) continue;
      points.push_back(in_model_frame(bundle.targets[t].position));
      colours.push_back(seen[t] ? std::array<uint8_t, 3>{255, 160, 0}
                                : std::array<uint8_t, 3>{240, 150, 190});
    }
    if (auto s = WritePointsPly((fs::path(out) / "uncovered.ply").string(), points, colours);
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
    std::fflush(stderr);
    if (o->json) {
      std::printf("%s\n", json.c_str());
    } else {
      PrintSummary(plan, *result, out);
    }
    return 0;
  };
}

}  // namespace covplan::cli
