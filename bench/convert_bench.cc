// convert_bench: db_bench-style benchmark of the model stage (paper §III-A; the paper's
// "prior info" took 71.7 s on the 183 m² building and 396.1 s on the 1,365 m² floor).
//
//   covplan_convert_bench [--robot spot] [--repeat N] MODEL...
//
// Each conversion runs in a forked child so its peak resident memory (wait4's ru_maxrss) is
// its own. Prints one row per model: seconds per stage (best of N), total, peak MiB.
// No cache is involved: every run converts from the mesh file.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/util/stages.h"

namespace {

struct Run {
  std::map<std::string, double> seconds;
  double total = 0;
  double peak_mib = 0;
  unsigned long long targets = 0, triangles = 0;
  double walkable_m2 = 0;
  bool ok = false;
};

// Converts in a child; the child writes its numbers through a pipe.
Run ConvertInChild(const std::string& model, const covplan::v1::ConversionParams& params) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  std::fflush(stdout);  // the child must not inherit unwritten output
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    covplan::Context ctx;
    auto b = covplan::ConvertModel(model, params, ctx);
    std::string out;
    if (b.ok()) {
      for (const auto& [stage, s] : ctx.timings()) out += stage + " " + std::to_string(s) + "\n";
      out += "n_targets " + std::to_string(b->targets.size()) + "\n";
      out += "n_triangles " + std::to_string(b->mesh.triangles.size()) + "\n";
      out += "n_walkable_m2 " + std::to_string(b->manifest.stats().walkable_area_m2()) + "\n";
    } else {
      out = "error " + std::string(b.status().message()) + "\n";
    }
    if (write(fds[1], out.data(), out.size()) < 0) _exit(2);
    _exit(b.ok() ? 0 : 1);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<size_t>(n));
  close(fds[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  Run r;
  r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!r.ok) {
    std::fprintf(stderr, "%s: %s", model.c_str(), text.c_str());
    return r;
  }
  r.peak_mib = usage.ru_maxrss / 1024.0;
  char name[64];
  double value;
  for (const char* p = text.c_str(); std::sscanf(p, "%63s %lf", name, &value) == 2;) {
    const std::string key = name;
    if (key == "n_targets")
      r.targets = static_cast<unsigned long long>(value);
    else if (key == "n_triangles")
      r.triangles = static_cast<unsigned long long>(value);
    else if (key == "n_walkable_m2")
      r.walkable_m2 = value;
    else {
      r.seconds[key] = value;
      r.total += value;
    }
    p = std::strchr(p, '\n');
    if (p == nullptr) break;
    ++p;
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string robot = "spot";
  int repeat = 3;
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--robot" && i + 1 < argc)
      robot = argv[++i];
    else if (a == "--repeat" && i + 1 < argc)
      repeat = std::max(1, std::atoi(argv[++i]));
    else
      models.push_back(a);
  }
  if (models.empty()) {
    std::fprintf(stderr, "usage: %s [--robot NAME] [--repeat N] MODEL...\n", argv[0]);
    return 2;
  }
  auto profile = covplan::LoadRobotProfile(robot);
  if (!profile.ok()) {
    std::fprintf(stderr, "%s\n", std::string(profile.status().message()).c_str());
    return 1;
  }
  covplan::v1::ConversionParams params;
  *params.mutable_robot() = *profile;
  std::printf("covplan_convert_bench: robot %s, best of %d, %ld cores\n", robot.c_str(), repeat,
              sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("%-28s %9s %8s", "model", "triangles", "targets");
  for (std::string_view s : covplan::stages::kModelStages) {
    std::printf(" %9.9s", std::string(s).c_str());
  }
  std::printf(" %8s %8s\n", "total_s", "peak_MiB");
  int failures = 0;
  for (const auto& model : models) {
    Run best;
    for (int i = 0; i < repeat; ++i) {
      Run r = ConvertInChild(model, params);
      if (!r.ok) {
        ++failures;
        break;
      }
      if (!best.ok || r.total < best.total) best = r;
      best.peak_mib = std::max(best.peak_mib, r.peak_mib);
    }
    if (!best.ok) continue;
    std::printf("%-28.28s %9llu %8llu", std::filesystem::path(model).filename().c_str(),
                best.triangles, best.targets);
    for (std::string_view s : covplan::stages::kModelStages) {
      std::printf(" %9.2f", best.seconds[std::string(s)]);
    }
    std::printf(" %8.2f %8.0f\n", best.total, best.peak_mib);
  }
  return failures == 0 ? 0 : 1;
}
