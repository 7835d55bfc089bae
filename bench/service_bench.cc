// service_bench: what the service costs on top of the planner (issue 5's goals).
//
//   covplan_service_bench [MODEL]   (default: the bundled artificial building)
//
// Starts the real covplan-server on a free loopback port, uploads the model and waits for it,
// then measures: one job end to end (create, watch, fetch the plan) against the same plan
// built in-process from the same cached bundle; 8 concurrent jobs; a sweep of 9 combinations
// against one plan.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "bench/bench_server.h"
#include "client/remote/remote_client.h"
#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_options.h"
#include "covplan/v1/service.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const std::string model = argc > 1 ? argv[1] : covplan::DataDir() + "/artificial_building.obj";
  covplan::BenchServer server("covplan_service_bench", {"--workers", "2", "--queue", "64"});
  if (!server.ready()) return 1;
  const std::string& address = server.address();
  const std::string& data = server.data_dir();
  covplan::remote::RemoteClient client(address, 600);
  auto uploaded = client.Upload("bench", model);
  if (!uploaded.ok()) return 1;
  auto ready = client.WaitForModel(uploaded->name(), 600);
  if (!ready.ok() || ready->state() != covplan::v1::Model::READY) return 1;
  covplan::v1::PlanOptions options;
  options.set_seed(1);

  auto remote_job = [&](const covplan::v1::PlanOptions& o) {
    auto t0 = Clock::now();
    auto job = client.CreatePlanJob(uploaded->name(), o);
    auto done = client.Watch(job->name(), nullptr, 600);
    auto plan = client.GetPlan(done->name());
    (void)plan;
    return Since(t0);
  };
  remote_job(options);  // warms the server's bundle cache
  std::vector<double> remote, local;
  for (int i = 0; i < 5; ++i) remote.push_back(remote_job(options));

  // Local: the same plan from the same cached bundle, loaded once.
  auto bundle = covplan::LoadBundle(data + "/bundles/" + ready->version(), ready->version());
  if (!bundle.ok()) return 1;
  auto request = covplan::ToPlanRequest(options, *bundle);
  for (int i = 0; i < 5; ++i) {
    covplan::Context ctx;
    auto t0 = Clock::now();
    auto plan = covplan::BuildPlan(*bundle, *request, ctx);
    local.push_back(Since(t0));
  }
  const double r = Median(remote), l = Median(local);
  std::printf("covplan_service_bench: %s, 2 workers\n", fs::path(model).filename().c_str());
  std::printf("  one job, cached model   remote %.3f s   local %.3f s   overhead %+.1f %%\n", r, l,
              100 * (r / l - 1));

  auto t0 = Clock::now();
  std::vector<std::string> names;
  for (int i = 0; i < 8; ++i) {
    covplan::v1::PlanOptions o = options;
    o.set_seed(100 + i);
    names.push_back(client.CreatePlanJob(uploaded->name(), o)->name());
  }
  int succeeded = 0;
  for (const auto& n : names) {
    succeeded += client.Watch(n, nullptr, 600)->state() == covplan::v1::Job::SUCCEEDED;
  }
  std::printf("  8 concurrent jobs       %d succeeded in %.2f s (%.2f s per job)\n", succeeded,
              Since(t0), Since(t0) / 8);

  covplan::v1::SweepAxes axes;
  for (uint32_t m : {100u, 150u, 200u}) axes.add_min_reward(m);
  for (const char* s : {"greedy", "greedy_no_redundancy", "probabilistic"}) axes.add_selector(s);
  t0 = Clock::now();
  auto sweep = client.CreateSweep(uploaded->name(), options, axes);
  auto sweep_done = client.Watch(sweep->name(), nullptr, 600);
  const double sweep_s = Since(t0);
  std::printf("  sweep of %d combinations %.2f s = %.2f x one plan (%u reward computations)\n",
              sweep_done->sweep_result().rows_size(), sweep_s, sweep_s / r,
              sweep_done->sweep_result().reward_computations());
  return 0;
}
