// Metrics: the service's Prometheus metrics, one registry per process (as Prometheus client
// libraries keep a default registry), rendered in the text exposition format 0.0.4
// (https://prometheus.io/docs/instrumenting/exposition_formats/). Names follow Prometheus
// conventions: base units in the name (`_seconds`, `_bytes`), `_total` for counters, and no
// unbounded label values (no job, project or session ids). Every family is declared in
// metrics.cc, so the whole set is in one place; using an undeclared name is a programming error
// and is ignored.
//
// Thread safety: every method may be called from any thread.
#ifndef COVPLAN_SERVER_METRICS_H_
#define COVPLAN_SERVER_METRICS_H_

#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace covplan::server {

using Labels = std::vector<std::pair<std::string, std::string>>;

class Metrics {
 public:
  enum class Type { kCounter, kGauge, kHistogram };

  static Metrics& Global();

  void Increment(const std::string& counter, const Labels& labels = {}, double by = 1.0);
  void Set(const std::string& gauge, const Labels& labels, double value);
  void Observe(const std::string& histogram, const Labels& labels, double value);
  // Called on every scrape before rendering, for gauges read from elsewhere (job counts from
  // the store, cache bytes, sessions).
  void AddCollector(std::function<void(Metrics&)> collector);

  std::string Render();

 private:
  struct Series {
    double value = 0;                     // counter, gauge; histogram: the sum
    std::vector<uint64_t> bucket_counts;  // histogram, per upper bound (not cumulative)
    uint64_t count = 0;                   // histogram
  };
  struct Family {
    Type type;
    std::string help;
    std::vector<double> buckets;  // histogram upper bounds, ascending (+Inf implied)
    std::map<Labels, Series> series;
  };
  Metrics();
  void Describe(const std::string& name, Type type, const std::string& help,
                std::vector<double> buckets = {});
  Series* Find(const std::string& name, const Labels& labels, Type type);

  std::mutex mu_;
  std::map<std::string, Family> families_;
  std::vector<std::function<void(Metrics&)>> collectors_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_METRICS_H_
