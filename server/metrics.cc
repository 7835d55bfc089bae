#include "server/metrics.h"

#include <cmath>
#include <cstdio>

namespace covplan::server {
namespace {

// Label values escaped as the exposition format asks: backslash, double quote, newline.
std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

std::string Number(double v) {
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  if (std::isnan(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.15g", v);
  return buf;
}

std::string LabelText(const Labels& labels, const std::string& extra_name = "",
                      const std::string& extra_value = "") {
  std::string out;
  for (const auto& [k, v] : labels) {
    out += (out.empty() ? "" : ",") + k + "=\"" + Escape(v) + "\"";
  }
  if (!extra_name.empty())
    out += (out.empty() ? "" : ",") + extra_name + "=\"" + extra_value + "\"";
  return out.empty() ? "" : "{" + out + "}";
}

}  // namespace

Metrics& Metrics::Global() {
  static Metrics* metrics = new Metrics();  // never destroyed: used until the process ends
  return *metrics;
}

Metrics::Metrics() {
  Describe("covplan_jobs", Type::kGauge, "Planning jobs in the job store, by state.");
  // Stages of BuildPlan (paper §III): candidates, reward, selection, tsp_costs, tsp_order,
  // route; from a fraction of a second (the artificial building) to minutes (large floors).
  Describe("covplan_job_stage_duration_seconds", Type::kHistogram,
           "Wall-clock time of each planning stage.",
           {0.01, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300});
  Describe("covplan_model_cache_bytes", Type::kGauge,
           "Bytes of model bundles held in the in-memory cache.");
  Describe("covplan_model_cache_hits_total", Type::kCounter,
           "Bundle requests answered from the in-memory cache.");
  Describe("covplan_model_cache_misses_total", Type::kCounter,
           "Bundle requests that loaded the bundle from disk.");
  Describe("covplan_rays_cast_total", Type::kCounter,
           "Occlusion rays cast by the visibility stage (Embree and OctoMap checks).");
  Describe("covplan_rpc_requests_total", Type::kCounter,
           "gRPC calls finished, by method and status code.");
  Describe("covplan_execution_sessions", Type::kGauge,
           "Robot execution sessions held by this server process.");
  // The unlabelled series exist from the start, so a scrape sees them at 0.
  for (const char* name : {"covplan_model_cache_hits_total", "covplan_model_cache_misses_total",
                           "covplan_rays_cast_total"}) {
    Find(name, {}, Type::kCounter);
  }
  Find("covplan_model_cache_bytes", {}, Type::kGauge);
  Find("covplan_execution_sessions", {}, Type::kGauge);
}

void Metrics::Describe(const std::string& name, Type type, const std::string& help,
                       std::vector<double> buckets) {
  std::lock_guard<std::mutex> lock(mu_);
  families_[name] = Family{type, help, std::move(buckets), {}};
}

Metrics::Series* Metrics::Find(const std::string& name, const Labels& labels, Type type) {
  auto it = families_.find(name);
  if (it == families_.end() || it->second.type != type) return nullptr;
  Series& s = it->second.series[labels];
  if (type == Type::kHistogram && s.bucket_counts.empty()) {
    s.bucket_counts.assign(it->second.buckets.size(), 0);
  }
  return &s;
}

void Metrics::Increment(const std::string& name, const Labels& labels, double by) {
  std::lock_guard<std::mutex> lock(mu_);
  if (Series* s = Find(name, labels, Type::kCounter); s != nullptr && by >= 0) s->value += by;
}

void Metrics::Set(const std::string& name, const Labels& labels, double value) {
  std::lock_guard<std::mutex> lock(mu_);
  if (Series* s = Find(name, labels, Type::kGauge)) s->value = value;
}

void Metrics::Observe(const std::string& name, const Labels& labels, double value) {
  std::lock_guard<std::mutex> lock(mu_);
  Series* s = Find(name, labels, Type::kHistogram);
  if (s == nullptr) return;
  const auto& bounds = families_[name].buckets;
  for (size_t i = 0; i < bounds.size(); ++i) {
    if (value <= bounds[i]) {
      s->bucket_counts[i]++;
      break;
    }
  }
  s->count++;
  s->value += value;
}

void Metrics::AddCollector(std::function<void(Metrics&)> collector) {
  std::lock_guard<std::mutex> lock(mu_);
  collectors_.push_back(std::move(collector));
}

std::string Metrics::Render() {
  std::vector<std::function<void(Metrics&)>> collectors;
  {
    std::lock_guard<std::mutex> lock(mu_);
    collectors = collectors_;
  }
  for (auto& c : collectors) c(*this);
  std::lock_guard<std::mutex> lock(mu_);
  std::string out;
  for (const auto& [name, f] : families_) {
    static const char* kTypeName[] = {"counter", "gauge", "histogram"};
    out += "# HELP " + name + " " + f.help + "\n";
    out += "# TYPE " + name + " " + kTypeName[static_cast<int>(f.type)] + "\n";
    for (const auto& [labels, s] : f.series) {
      if (f.type != Type::kHistogram) {
        out += name + LabelText(labels) + " " + Number(s.value) + "\n";
        continue;
      }
      uint64_t cumulative = 0;
      for (size_t i = 0; i < f.buckets.size(); ++i) {
        cumulative += s.bucket_counts[i];
        out += name + "_bucket" + LabelText(labels, "le", Number(f.buckets[i])) + " " +
               std::to_string(cumulative) + "\n";
      }
      out +=
          name + "_bucket" + LabelText(labels, "le", "+Inf") + " " + std::to_string(s.count) + "\n";
      out += name + "_sum" + LabelText(labels) + " " + Number(s.value) + "\n";
      out += name + "_count" + LabelText(labels) + " " + std::to_string(s.count) + "\n";
    }
  }
  return out;
}

}  // namespace covplan::server
