// Metrics and logs of the real server: /metrics parses as Prometheus text (by the rules of the
// exposition format here, and by the Prometheus Python client's own parser), its counters move
// when a job runs, and --log-format json writes one JSON object per line with the fields the
// log shippers key on.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "covplan/v1/service.pb.h"
#include "tests/support/sample_plan.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

// Last: httplib.h (through OpenSSL) defines macros that break Eigen's headers.
#include <httplib.h>  // NOLINT(build/include_order)

namespace covplan {
namespace {

// Sample name (with its labels) -> value; fails the test on any line that breaks the format.
std::map<std::string, double> ParsePrometheus(const std::string& text) {
  static const std::regex kHelp(R"(^# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) .+$)");
  static const std::regex kType(R"(^# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram)$)");
  static const std::regex kSample(
      R"(^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\]|\\.)*")"
      R"((?:,[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\]|\\.)*")*\})? ([-+]?[0-9.eE+-]+|\+Inf|NaN)$)");
  std::map<std::string, std::string> types;
  std::map<std::string, double> samples;
  std::istringstream in(text);
  std::smatch m;
  for (std::string line; std::getline(in, line);) {
    if (std::regex_match(line, m, kHelp)) continue;
    if (std::regex_match(line, m, kType)) {
      EXPECT_FALSE(types.count(m[1])) << "family declared twice: " << line;
      types[m[1]] = m[2];
      continue;
    }
    EXPECT_TRUE(std::regex_match(line, m, kSample)) << "not Prometheus text: " << line;
    if (m.empty()) continue;
    std::string family = m[1];
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string f = family.substr(0, family.size() - std::strlen(suffix));
      if (family.size() > std::strlen(suffix) && family.ends_with(suffix) && types.count(f) &&
          types[f] == "histogram") {
        family = f;
      }
    }
    EXPECT_TRUE(types.count(family)) << "sample before its # TYPE: " << line;
    samples[std::string(m[1]) + std::string(m[2])] = std::stod(m[3]);
  }
  return samples;
}

std::string Scrape(int port) {
  httplib::Client http("127.0.0.1", port);
  auto res = http.Get("/metrics");
  EXPECT_TRUE(res) << "no answer from /metrics";
  if (!res) return "";
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->get_header_value("Content-Type").find("text/plain"), std::string::npos);
  return res->body;
}

TEST(Observability, MetricsParseAndMoveWhenAJobRuns) {
  Server server(testing_util::FreshDir("metrics"), {"--metrics-listen", "127.0.0.1:0"});
  const int metrics_port = server.metrics_port();
  ASSERT_GT(metrics_port, 0);
  const auto before = ParsePrometheus(Scrape(metrics_port));
  EXPECT_EQ(before.at("covplan_jobs{state=\"SUCCEEDED\"}"), 0);
  EXPECT_EQ(before.at("covplan_rays_cast_total"), 0);
  EXPECT_EQ(before.at("covplan_execution_sessions"), 0);

  remote::RemoteClient client(server.address());
  {
    auto planned = PlanSampleBuilding(client, "metrics");
    ASSERT_TRUE(planned.ok()) << planned.status();
  }
  EXPECT_FALSE(client.GetJob("projects/metrics/jobs/none").ok());

  const std::string text = Scrape(metrics_port);
  const auto after = ParsePrometheus(text);
  EXPECT_EQ(after.at("covplan_jobs{state=\"SUCCEEDED\"}"), 1);
  EXPECT_GT(after.at("covplan_rays_cast_total"), 1e5) << "the reward stage casts rays";
  EXPECT_EQ(after.at("covplan_model_cache_misses_total"), 1);
  EXPECT_GT(after.at("covplan_model_cache_bytes"), 0);
  EXPECT_EQ(after.at("covplan_job_stage_duration_seconds_count{stage=\"reward\"}"), 1);
  EXPECT_EQ(after.at("covplan_job_stage_duration_seconds_bucket{stage=\"reward\",le=\"+Inf\"}"), 1);
  EXPECT_GE(after.at("covplan_rpc_requests_total{code=\"OK\","
                     "method=\"covplan.v1.PlanningService/CreatePlanJob\"}"),
            1);
  EXPECT_EQ(after.at("covplan_rpc_requests_total{code=\"NOT_FOUND\","
                     "method=\"covplan.v1.PlanningService/GetJob\"}"),
            1);
  // No job, project or model ids in any label.
  EXPECT_EQ(text.find("projects/"), std::string::npos);

  // The Prometheus project's own parser (python3-prometheus-client) reads it too.
  const std::string path = testing_util::FreshDir("metrics_text") + "/metrics.txt";
  std::ofstream(path) << text;
  const std::string cmd =
      "/usr/bin/python3 -c 'import sys; from prometheus_client.parser import "
      "text_string_to_metric_families as p; fams = list(p(open(sys.argv[1]).read())); "
      "sys.exit(0 if len(fams) >= 8 else 1)' " +
      path;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST(Observability, JsonLogsAreOneObjectPerLineWithProjectAndJob) {
  const std::string dir = testing_util::FreshDir("json_logs");
  const std::string log = dir + "/server.log";
  {
    Server server(dir + "/data", {"--log-format", "json"}, log);
    remote::RemoteClient client(server.address());
    auto planned = PlanSampleBuilding(client, "logs");
    ASSERT_TRUE(planned.ok()) << planned.status();
  }  // SIGTERM: the shutdown is logged too
  // Read by Python's json module, not google.protobuf.Struct: Struct is a map field, which
  // Debian's libprotobuf lays out differently from ThreadSanitizer-built code.
  const std::string cmd = "/usr/bin/python3 - '" + log + R"(' <<'EOF'
import json, re, sys
lines = with_job = 0
shutdown = False
for line in open(sys.argv[1]):
    o = json.loads(line)
    assert isinstance(o, dict), "not a JSON object: " + line
    for key in ("timestamp", "level", "project", "job", "message"):
        assert key in o, key + " missing in " + line
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z", o["timestamp"]), line
    if o["job"]:
        with_job += 1
        assert o["project"] == "logs", line
    shutdown |= "shutting down" in o["message"]
    lines += 1
print(lines, "lines,", with_job, "with a job, shutdown logged:", shutdown)
sys.exit(0 if lines >= 4 and with_job >= 2 and shutdown else 1)
EOF
)";
  EXPECT_EQ(std::system(cmd.c_str()), 0)
      << "wanted: at least 4 JSON lines, 2 with the job (RUNNING, SUCCEEDED), the shutdown; log: "
      << log;
}

}  // namespace
}  // namespace covplan
