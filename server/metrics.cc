#include "server/metrics.h"

#include <prometheus/text_serializer.h>

namespace covplan::server {
namespace {

using prometheus::BuildCounter;
using prometheus::BuildGauge;
using prometheus::BuildHistogram;

}  // namespace

Metrics& Metrics::Global() {
  static Metrics* metrics = new Metrics();  // never destroyed: used until the process ends
  return *metrics;
}

Metrics::Metrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      jobs(BuildGauge()
               .Name("covplan_jobs")
               .Help("Planning jobs in the job store, by state.")
               .Register(*registry_)),
      job_stage_duration_seconds(BuildHistogram()
                                     .Name("covplan_job_stage_duration_seconds")
                                     .Help("Wall-clock time of each planning stage.")
                                     .Register(*registry_)),
      model_cache_bytes(BuildGauge()
                            .Name("covplan_model_cache_bytes")
                            .Help("Bytes of model bundles held in the in-memory cache.")
                            .Register(*registry_)
                            .Add({})),
      model_cache_hits(BuildCounter()
                           .Name("covplan_model_cache_hits_total")
                           .Help("Bundle requests answered from the in-memory cache.")
                           .Register(*registry_)
                           .Add({})),
      model_cache_misses(BuildCounter()
                             .Name("covplan_model_cache_misses_total")
                             .Help("Bundle requests that loaded the bundle from disk.")
                             .Register(*registry_)
                             .Add({})),
      rays_cast(
          BuildCounter()
              .Name("covplan_rays_cast_total")
              .Help("Occlusion rays cast by the visibility stage (Embree and OctoMap checks).")
              .Register(*registry_)
              .Add({})),
      rpc_requests(BuildCounter()
                       .Name("covplan_rpc_requests_total")
                       .Help("gRPC calls finished, by method and status code.")
                       .Register(*registry_)),
      execution_sessions(BuildGauge()
                             .Name("covplan_execution_sessions")
                             .Help("Robot execution sessions held by this server process.")
                             .Register(*registry_)
                             .Add({})),
      replica_info(BuildGauge()
                       .Name("covplan_replica_info")
                       .Help("This replica: its --replica-id and its job store's backend (1).")
                       .Register(*registry_)),
      replica_jobs_running(BuildGauge()
                               .Name("covplan_replica_jobs_running")
                               .Help("Planning jobs this replica runs now (covplan_jobs counts "
                                     "the store's, every replica's).")
                               .Register(*registry_)
                               .Add({})),
      store_up(BuildGauge()
                   .Name("covplan_store_up")
                   .Help("1 when the job store answered the last readiness check, else 0.")
                   .Register(*registry_)
                   .Add({})) {}

void Metrics::ObserveStage(const std::string& stage, double seconds) {
  // Stages of BuildPlan (paper §III): candidates, reward, selection, tsp_costs, tsp_order,
  // route; from a fraction of a second (the artificial building) to minutes (large floors).
  static const prometheus::Histogram::BucketBoundaries kBuckets = {
      0.01, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300};
  job_stage_duration_seconds.Add({{"stage", stage}}, kBuckets).Observe(seconds);
}

void Metrics::AddCollector(std::function<void(Metrics&)> collector) {
  std::lock_guard<std::mutex> lock(mu_);
  collectors_.push_back(std::move(collector));
}

std::string Metrics::Render() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& c : collectors_) c(*this);
  }
  return prometheus::TextSerializer().Serialize(registry_->Collect());
}

}  // namespace covplan::server
