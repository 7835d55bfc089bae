// replicas_bench: planning throughput of 1 and of 2 covplan-server replicas sharing one
// PostgreSQL job store and one data folder (issue 24), and the time a replica's death costs a
// job. A PostgreSQL server is started for it on loopback (tests/support/postgres_server.h).
//   For each replica count: a fresh database; the replicas, each with --workers W (a pod's
//   CPUs); the sample building uploaded through the first; J plan jobs (distinct seeds) created
//   round-robin through the replicas at once; the time until all have SUCCEEDED, and how many
//   each replica ran.
//   Then, with 2 replicas: a job running on one, that replica killed with -9; the seconds until
//   the other starts it again (the lease, --job-lease-seconds L, plus a poll).
//
//   --pin puts replica r on CPU r alone (taskset), as pods of one CPU each would be; without it
//   every replica may use every CPU (a job's stages are parallel, so one replica already keeps
//   them busy).
//
//   covplan_replicas_bench [--jobs 24] [--workers 1] [--spacing 0.3] [--lease 5] [--pin]
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_server.h"
#include "client/remote/remote_client.h"
#include "covplan/v1/service.pb.h"
#include "tests/support/postgres_server.h"

namespace {

using Clock = std::chrono::steady_clock;
using covplan::v1::Job;

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

covplan::v1::PlanOptions Options(int seed, double spacing) {
  covplan::v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  o.set_selector("greedy");
  o.set_candidate_spacing_m(spacing);
  o.set_seed(seed);
  return o;
}

struct Replicas {
  std::vector<std::unique_ptr<covplan::BenchServer>> servers;
  std::vector<std::unique_ptr<covplan::remote::RemoteClient>> clients;
  std::string model;
};

bool StartReplicas(covplan::testing_util::TestPostgres& pg, int count, int workers, double lease,
                   bool pin, Replicas& out) {
  auto uri = pg.NewDatabase("replicas_bench_" + std::to_string(count));
  if (!uri.ok()) {
    std::fprintf(stderr, "%s\n", std::string(uri.status().message()).c_str());
    return false;
  }
  const std::string data =
      (std::filesystem::temp_directory_path() / ("covplan_replicas_bench_" + std::to_string(count)))
          .string();
  std::filesystem::remove_all(data);
  std::filesystem::create_directories(data);
  for (int r = 0; r < count; ++r) {
    const std::string id = "replica-" + std::to_string(r);
    out.servers.push_back(std::make_unique<covplan::BenchServer>(
        "covplan_replicas_bench_" + id,
        std::vector<std::string>{"--store", *uri, "--replica-id", id, "--workers",
                                 std::to_string(workers), "--job-lease-seconds",
                                 std::to_string(lease), "--queue", "1000", "--max-jobs-per-project",
                                 "1000"},
        data));
    if (!out.servers.back()->ready()) return false;
    if (pin) {  // every thread of the process, and so the threads they start later
      const std::string cmd = "taskset -a -cp " +
                              std::to_string(r % std::thread::hardware_concurrency()) + " " +
                              std::to_string(out.servers.back()->pid()) + " >/dev/null";
      if (std::system(cmd.c_str()) != 0) return false;
    }
    out.clients.push_back(
        std::make_unique<covplan::remote::RemoteClient>(out.servers.back()->address(), 600));
  }
  auto uploaded = out.clients[0]->Upload(
      "bench", std::string(COVPLAN_SOURCE_DATA_DIR) + "/artificial_building.obj");
  if (!uploaded.ok()) return false;
  auto ready = out.clients[0]->WaitForModel(uploaded->name(), 600);
  if (!ready.ok() || ready->state() != covplan::v1::Model::READY) return false;
  out.model = uploaded->name();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int jobs = 24, workers = 1;
  bool pin = false;  // replica r on CPU r only: pods of one CPU each
  double spacing = 0.3, lease = 5;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--jobs") jobs = std::atoi(argv[++i]);
    if (a == "--workers") workers = std::atoi(argv[++i]);
    if (a == "--spacing") spacing = std::atof(argv[++i]);
    if (a == "--lease") lease = std::atof(argv[++i]);
  }
  for (int i = 1; i < argc; ++i) pin = pin || std::string(argv[i]) == "--pin";
  auto pg = covplan::testing_util::TestPostgres::Start();
  if (!pg.ok()) {
    std::fprintf(stderr, "covplan_replicas_bench: %s\n",
                 std::string(pg.status().message()).c_str());
    return 1;
  }
  std::printf(
      "covplan_replicas_bench: %d jobs (sample building, %.2f m spacing, greedy), "
      "--workers %d per replica, %u hardware threads\n",
      jobs, spacing, workers, std::thread::hardware_concurrency());
  std::printf(
      "| replicas | jobs | seconds | jobs / min | jobs per replica |\n|---|---|---|---|---|\n");
  double one_replica_rate = 0;
  for (int count : {1, 2}) {
    Replicas r;
    if (!StartReplicas(**pg, count, workers, lease, pin, r)) {
      std::fprintf(stderr, "covplan_replicas_bench: the replicas did not start\n");
      return 1;
    }
    // One job first: every replica loads the bundle before the clock starts.
    for (auto& c : r.clients) {
      auto warm = c->CreatePlanJob(r.model, Options(0, spacing));
      if (!warm.ok() || c->Watch(warm->name(), nullptr, 600)->state() != Job::SUCCEEDED) return 1;
    }
    const auto t0 = Clock::now();
    std::vector<std::string> names;
    for (int j = 0; j < jobs; ++j) {
      auto job = r.clients[j % count]->CreatePlanJob(r.model, Options(j + 1, spacing));
      if (!job.ok()) {
        std::fprintf(stderr, "create: %s\n", std::string(job.status().message()).c_str());
        return 1;
      }
      names.push_back(job->name());
    }
    std::map<std::string, int> per_replica;
    for (const auto& name : names) {
      auto done = r.clients[0]->Watch(name, nullptr, 3600);
      if (!done.ok() || done->state() != Job::SUCCEEDED) {
        std::fprintf(stderr, "job %s did not succeed\n", name.c_str());
        return 1;
      }
      ++per_replica[done->replica()];
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const double rate = jobs / seconds * 60;
    if (count == 1) one_replica_rate = rate;
    std::string spread;
    for (const auto& [id, n] : per_replica)
      spread += (spread.empty() ? "" : ", ") + id + " " + std::to_string(n);
    std::printf("| %d | %d | %.1f | %.1f%s | %s |\n", count, jobs, seconds, rate,
                count == 1
                    ? ""
                    : (" (" + std::to_string(rate / one_replica_rate).substr(0, 4) + "x)").c_str(),
                spread.c_str());
    std::fflush(stdout);

    if (count == 2) {  // a replica dies in the middle of a job
      auto victim = r.clients[0]->CreatePlanJob(r.model, Options(9999, spacing / 1.5));
      if (!victim.ok()) return 1;
      Job running;
      for (int i = 0; i < 3000; ++i) {
        auto got = r.clients[1]->GetJob(victim->name());
        if (got.ok()) running = *got;
        if (running.state() == Job::RUNNING && running.stage() != "loading model") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      const int dead = running.replica() == "replica-0" ? 0 : 1;
      r.servers[dead]->Stop(SIGKILL);
      const int64_t killed = NowMs();
      auto taken = r.clients[1 - dead]->Watch(victim->name(), nullptr, 600);
      if (!taken.ok() || taken->state() != Job::SUCCEEDED || taken->attempt() != 2) {
        std::fprintf(stderr, "the killed replica's job was not taken over\n");
        return 1;
      }
      std::printf(
          "\nkill -9 of %s during a job: taken over by %s after %.2f s "
          "(--job-lease-seconds %.0f), done %.2f s after the kill\n",
          running.replica().c_str(), taken->replica().c_str(),
          (taken->start_time_unix_ms() - killed) / 1000.0, lease,
          (taken->end_time_unix_ms() - killed) / 1000.0);
    }
  }
  return 0;
}
