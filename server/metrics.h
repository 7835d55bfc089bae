// Metrics: the service's Prometheus metrics on a prometheus-cpp registry, one per process (as
// Prometheus client libraries keep a default registry), rendered in the text exposition format
// 0.0.4 by prometheus-cpp's TextSerializer. Names follow Prometheus conventions: base units in
// the name (`_seconds`, `_bytes`), `_total` for counters, and no unbounded label values (no
// job, project or session ids). Every family is a member here, declared in metrics.cc: a metric
// is used by its member, never by a name string.
//
// Thread safety: every member and method may be used from any thread (prometheus-cpp's
// families and metrics are thread-safe; collectors are run one scrape at a time).
#ifndef COVPLAN_SERVER_METRICS_H_
#define COVPLAN_SERVER_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace covplan::server {

class Metrics {
 private:
  std::shared_ptr<prometheus::Registry> registry_;  // first: the families below live in it

 public:
  static Metrics& Global();

  prometheus::Family<prometheus::Gauge>& jobs;  // {state}: jobs in the job store
  // {stage}: BuildPlan's stages, with StageBuckets() (Observe through ObserveStage).
  prometheus::Family<prometheus::Histogram>& job_stage_duration_seconds;
  prometheus::Gauge& model_cache_bytes;
  prometheus::Counter& model_cache_hits;
  prometheus::Counter& model_cache_misses;
  prometheus::Counter& rays_cast;
  prometheus::Family<prometheus::Counter>& rpc_requests;  // {method, code}
  prometheus::Gauge& execution_sessions;
  // Which replica this is ({replica, store}: its --replica-id and "sqlite" or "postgres"; value
  // 1), the jobs it runs now, and whether its job store answered the last readiness check.
  prometheus::Family<prometheus::Gauge>& replica_info;
  prometheus::Gauge& replica_jobs_running;
  prometheus::Gauge& store_up;

  void ObserveStage(const std::string& stage, double seconds);
  // Called on every scrape before rendering, for gauges read from elsewhere (job counts from
  // the store, cache bytes, sessions).
  void AddCollector(std::function<void(Metrics&)> collector);
  std::string Render();

 private:
  Metrics();
  std::mutex mu_;
  std::vector<std::function<void(Metrics&)>> collectors_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_METRICS_H_
