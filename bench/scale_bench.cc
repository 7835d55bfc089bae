// Building-scale benchmark: `covplan plan` end to end, cold (a fresh bundle cache each run), on
// the generated building with 1, 2, 5 and 10 storeys of 50 × 30 m (1,500 m² each) and on the
// Willow Garage office (first). Each run is its own process, so its peak memory is its own: the
// peak resident set of the CLI and of its conversion child (ChildResult::peak_rss_bytes); the
// disk is synced before each.
//
//   covplan_scale_bench [--storeys 1,2,5,10] [--width 50] [--depth 30] [--willow 1]
//                       [--work-dir /tmp/covplan_scale_bench] [--repeat 3]
//
// Per row, the fastest of --repeat runs: reachable floor, targets, candidates, stops, seconds of
// the model stage, the reward stage, the rest of the plan and the whole process; the reward stage's
// exact occlusion rays and the cull's sample rays; peak memory. Last: the growth exponent b of
// total time ≈ a · (reachable area)^b over the generated rows (least squares in log-log), and of
// the reward stage alone.
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_split.h"
#include "bench/bench_buildings.h"
#include "core/util/child_process.h"
#include "core/util/file_io.h"
#include "covplan/v1/plan.pb.h"

namespace {

namespace fs = std::filesystem;

struct Row {
  std::string name;
  bool generated = false;
  double reachable_m2 = 0, model_s = 0, reward_s = 0, rest_s = 0, total_s = 0, peak_gib = 0;
  uint64_t targets = 0, candidates = 0, stops = 0, exact_rays = 0, cull_rays = 0;
};

bool PlanRowOnce(const std::string& model, const std::string& dir, Row& row) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Each run alone: the last run's bundle (560 MB for 10 storeys) on disk first, so its
  // writeback does not run during this one.
  sync();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::string out = dir + "/out";
  const auto start = std::chrono::steady_clock::now();
  const covplan::ChildResult run = covplan::RunChild(
      {COVPLAN_CLI_BIN, "plan", model, "--cache", dir + "/cache", "--out", out, "--quiet"}, dir,
      covplan::ChildLimits{});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (run.exit_code != 0) {
    std::fprintf(stderr, "covplan plan %s failed (%s): see %s/stderr.txt\n", model.c_str(),
                 covplan::DescribeFailure(run, 0).c_str(), dir.c_str());
    return false;
  }
  auto json = covplan::ReadFile(out + "/plan.json");
  covplan::v1::Plan plan;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = true;
  if (!json.ok() || !google::protobuf::util::JsonStringToMessage(*json, &plan, options).ok()) {
    std::fprintf(stderr, "cannot read %s/plan.json\n", out.c_str());
    return false;
  }
  row.total_s = seconds;
  row.peak_gib = static_cast<double>(run.peak_rss_bytes) / (1024.0 * 1024.0 * 1024.0);
  const auto& m = plan.metrics();
  row.targets = m.target_point_count();
  row.candidates = m.candidate_count();
  row.stops = m.viewpoint_count();
  row.cull_rays = m.cull_ray_count();
  for (const auto& c : m.checks()) {
    if (c.check() == "occlusion_embree") row.exact_rays = c.tested();
  }
  double plan_s = 0;
  for (const auto& s : m.stage_seconds()) {
    if (s.stage() == "reward") row.reward_s = s.seconds();
    if (s.stage() != "cache_load") plan_s += s.seconds();
  }
  row.rest_s = plan_s - row.reward_s;
  // The model stage ran in the conversion child; what is not the plan's stages is the model
  // stage with the bundle's write and read-back, the outputs and the process start.
  row.model_s = row.total_s - plan_s;
  for (const auto& s : plan.coverage().storeys()) row.reachable_m2 += s.reachable_area_m2();
  return true;
}

// The fastest of `repeat` runs (this 2-core VM's timings vary by ±20 % from run to run).
bool PlanRow(const std::string& model, const std::string& dir, int repeat, Row& row) {
  Row best;
  for (int k = 0; k < repeat; ++k) {
    Row run = row;
    if (!PlanRowOnce(model, dir, run)) return false;
    if (k == 0 || run.total_s < best.total_s) best = run;
  }
  row = best;
  return true;
}

// Least-squares slope of log(y) against log(x).
double Exponent(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  const double d = n * sxx - sx * sx;
  return d == 0 ? 0.0 : (n * sxy - sx * sy) / d;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> storeys = {1, 2, 5, 10};
  std::string width = "50", depth = "30", work = "/tmp/covplan_scale_bench";
  bool willow = true;
  int repeat = 3;
  using Value = const std::string&;
  if (!covplan::bench::ParseFlags(
          argc, argv,
          {{"--storeys",
            [&](Value v) {
              storeys.clear();
              for (auto s : absl::StrSplit(v, ',')) storeys.push_back(std::stoi(std::string(s)));
            }},
           {"--width", [&](Value v) { width = v; }},
           {"--depth", [&](Value v) { depth = v; }},
           {"--willow", [&](Value v) { willow = v != "0"; }},
           {"--work-dir", [&](Value v) { work = v; }},
           {"--repeat", [&](Value v) { repeat = std::max(1, std::stoi(v)); }}})) {
    return 2;
  }
  fs::create_directories(work);
  std::vector<Row> rows;
  const std::string willow_model =
      covplan::bench::SharedModelsDir() + "/willowgarage_office/willowgarage_visual.ply";
  if (willow && fs::exists(willow_model)) {
    Row row;
    row.name = "Willow Garage office";
    std::fprintf(stderr, "%s ...\n", row.name.c_str());
    if (!PlanRow(willow_model, work + "/willow", repeat, row)) return 1;
    rows.push_back(row);
  } else if (willow) {
    std::fprintf(stderr, "no %s: the Willow Garage row is left out\n", willow_model.c_str());
  }

  for (int n : storeys) {
    const std::string dir = work + "/storeys" + std::to_string(n);
    const std::string obj = work + "/storeys" + std::to_string(n) + ".obj";
    const covplan::ChildResult gen =
        covplan::RunChild({COVPLAN_CLI_BIN, "generate", "storeys", "--storeys", std::to_string(n),
                           "--width", width, "--depth", depth, "-o", obj},
                          work, covplan::ChildLimits{});
    if (gen.exit_code != 0) {
      std::fprintf(stderr, "covplan generate failed: %s\n",
                   covplan::DescribeFailure(gen, 0).c_str());
      return 1;
    }
    Row row;
    row.name = std::to_string(n) + (n == 1 ? " storey" : " storeys") + " " + width + "×" + depth;
    row.generated = true;
    std::fprintf(stderr, "%s ...\n", row.name.c_str());
    if (!PlanRow(obj, dir, repeat, row)) return 1;
    rows.push_back(row);
  }
  std::printf(
      "| building | reachable m² | targets | candidates | stops | model s | reward s | rest of "
      "plan s | total s | exact rays | cull rays | peak GiB |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> area, total, reward;
  for (const Row& r : rows) {
    std::printf(
        "| %s | %.0f | %llu | %llu | %llu | %.1f | %.1f | %.1f | %.1f | %.1f M | %.1f M "
        "| %.2f |\n",
        r.name.c_str(), r.reachable_m2, static_cast<unsigned long long>(r.targets),
        static_cast<unsigned long long>(r.candidates), static_cast<unsigned long long>(r.stops),
        r.model_s, r.reward_s, r.rest_s, r.total_s, r.exact_rays / 1e6, r.cull_rays / 1e6,
        r.peak_gib);
    if (r.generated && r.reachable_m2 > 0) {
      area.push_back(r.reachable_m2);
      total.push_back(r.total_s);
      reward.push_back(r.reward_s);
    }
  }
  if (area.size() >= 2) {
    std::printf(
        "\ngrowth exponent against reachable area (generated rows): total time %.2f, "
        "reward stage %.2f\n",
        Exponent(area, total), Exponent(area, reward));
  }
  return 0;
}
