#include "server/serve.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>

#include "core/util/file_io.h"
#include "server/api_error.h"
#include "server/auth.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/metrics_http.h"
#include "server/rpc_metrics_interceptor.h"
#include "server/viewer_http.h"

namespace covplan::server {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

absl::Status PrepareDataDir(const std::string& data_dir) {
  std::error_code ec;
  std::filesystem::create_directories(data_dir, ec);
  // A read-only or full data folder is said at start, in its words, not as SQLite's "unable to
  // open database file" or a first upload's failure.
  const std::string probe = data_dir + "/.covplan-write-check";
  auto written = WriteFileAtomic(probe, "ok\n");
  std::filesystem::remove(probe, ec);
  if (written.ok()) return absl::OkStatus();
  // Writable by its permissions, with a store already, yet the probe fails: a full disk. The
  // server serves what it has (models, plans, sessions' reads); writes fail clearly until there
  // is room.
  if (access(data_dir.c_str(), W_OK) == 0 &&
      std::filesystem::exists(data_dir + "/covplan.sqlite", ec)) {
    Log(LogLevel::kWarning, "the data directory " + data_dir + " cannot be written now (" +
                                std::string(written.message()) +
                                "): serving reads; uploads and jobs fail until the disk has room");
    return absl::OkStatus();
  }
  return absl::FailedPreconditionError(
      "the data directory " + data_dir + " is not writable (" + std::string(written.message()) +
      "); the server keeps its job store, uploads and bundles there");
}

int Serve(ServerConfig config, JobStore* store,
          std::shared_ptr<grpc::ServerCredentials> credentials) {
  config.models.data_dir = config.data_dir;
  {  // no answer names a folder of this server (api_error.h)
    std::error_code ec;
    const std::string data = std::filesystem::weakly_canonical(config.data_dir, ec).string();
    SetServerPaths(
        {{data, "<data dir>"},
         {config.data_dir, "<data dir>"},  // ignored unless absolute
         {std::filesystem::weakly_canonical(SharePath("", "."), ec).string(), "<share dir>"}});
  }
  // A PostgreSQL store is shared by replicas (job_manager.h); a SQLite file belongs to one.
  config.jobs.shared_store = store->backend() == "postgres";
  if (config.jobs.replica_id.empty()) config.jobs.replica_id = DefaultReplicaId();
  config.models.shared_store = config.jobs.shared_store;
  config.models.replica_id = config.jobs.replica_id;
  config.models.lease_s = config.jobs.lease_s;
  config.sessions.shared_store = config.jobs.shared_store;
  ModelManager models(store, config.models);
  JobManager jobs(store, &models, config.jobs);
  Log(LogLevel::kInfo, "replica " + jobs.replica_id() +
                           (config.jobs.shared_store ? ", sharing its job store with others"
                                                     : ", alone on its job store"));
  std::atomic<bool> stopping{false};
  Authorizer auth(store, !config.insecure_no_auth);
  if (config.insecure_no_auth) {
    Log(LogLevel::kWarning,
        "--insecure-no-auth: no access tokens are checked, every caller may read and change every "
        "project; for local development only");
  }
  ModelServiceImpl model_service(&models, config.service, &auth);
  ExecutionManager sessions(store, &models, config.session_idle_s, config.sessions);
  PlanningServiceImpl planning_service(&jobs, store, &sessions, &stopping, &auth);
  ExecutionServiceImpl execution_service(&sessions, &auth);
  ProfileServiceImpl profile_service;

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, credentials, &port);
  builder.SetMaxReceiveMessageSize(16 << 20);
  builder.SetMaxSendMessageSize(64 << 20);
  // Robots ping every 20 s to keep streams alive through NAT; accept that.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // The synchronous server holds a thread per call in flight (an upload, a robot's stream):
  // past the quota, new calls are RESOURCE_EXHAUSTED instead of new threads.
  grpc::ResourceQuota quota("covplan-server");
  quota.SetMaxThreads(config.max_rpc_threads);
  builder.SetResourceQuota(quota);
  builder.RegisterService(&model_service);
  builder.RegisterService(&planning_service);
  builder.RegisterService(&execution_service);
  builder.RegisterService(&profile_service);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(std::make_unique<RpcMetricsInterceptorFactory>());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    Log(LogLevel::kError,
        "cannot listen on " + config.listen + (config.tls.enabled() ? " (with TLS)" : ""));
    return 1;
  }
  auto& metrics = Metrics::Global();
  metrics.replica_info.Add({{"replica", jobs.replica_id()}, {"store", store->backend()}}).Set(1);
  metrics.AddCollector([store, &models, &sessions, &jobs](Metrics& m) {
    m.replica_jobs_running.Set(static_cast<double>(jobs.running_count()));
    const auto counts = store->CountJobsByState();
    for (int s = v1::Job::QUEUED; s <= v1::Job::CANCELLED; ++s) {
      if (!v1::Job::State_IsValid(s)) continue;
      const auto state = static_cast<v1::Job::State>(s);
      const auto it = counts.find(state);
      m.jobs.Add({{"state", v1::Job::State_Name(state)}})
          .Set(it == counts.end() ? 0.0 : static_cast<double>(it->second));
    }
    m.model_cache_bytes.Set(static_cast<double>(models.cache_bytes()));
    m.execution_sessions.Set(static_cast<double>(sessions.session_count()));
  });
  MetricsHttpServer metrics_http;
  std::string ports = "grpc " + std::to_string(port) + "\n";
  if (!config.metrics_listen.empty()) {
    const ViewerContext viewer{store, &sessions, &auth, ViewerDir()};
    auto metrics_port = metrics_http.Start(config.metrics_listen, [&](httplib::Server& http) {
      if (config.viewer) AddViewerRoutes(http, viewer);
    });
    if (!metrics_port.ok()) {
      Log(LogLevel::kError, std::string(metrics_port.status().message()));
      return 1;
    }
    ports += "metrics " + std::to_string(*metrics_port) + "\n";
    const std::string http_base =
        "http://" + config.metrics_listen.substr(0, config.metrics_listen.rfind(':')) + ":" +
        std::to_string(*metrics_port);
    Log(LogLevel::kInfo,
        "metrics on " + http_base + "/metrics" +
            (config.viewer ? "; a plan job's viewer at " + http_base +
                                 "/viewer/projects/{project}/jobs/{job}#token={token}"
                           : ""));
    if (config.viewer && config.tls.enabled()) {
      Log(LogLevel::kWarning,
          "--viewer with TLS: the viewer's port is plain HTTP, so browsers send project tokens "
          "in clear text unless a TLS proxy fronts " +
              http_base);
    }
  }
  // Health by service name too (grpc.health.v1: "" is the whole server); all go NOT_SERVING
  // together at shutdown.
  for (const char* service : {"covplan.v1.ModelService", "covplan.v1.PlanningService",
                              "covplan.v1.ExecutionService", "covplan.v1.ProfileService"}) {
    server->GetHealthCheckService()->SetServingStatus(service, true);
  }
  server->GetHealthCheckService()->SetServingStatus(true);
  // Readiness (health service "readiness", what the Kubernetes readiness probe asks): the job
  // store answers. Checked every 5 s; the overall status (liveness) does not depend on it, so a
  // database outage takes replicas out of the Service without restarting them.
  std::mutex readiness_mu;
  std::condition_variable readiness_cv;
  bool readiness_stop = false;  // under readiness_mu
  std::thread readiness([&] {
    std::unique_lock<std::mutex> lock(readiness_mu);
    for (bool last = true; !readiness_stop;) {
      const bool up = store->schema_version() >= 0;
      metrics.store_up.Set(up ? 1 : 0);
      server->GetHealthCheckService()->SetServingStatus("readiness", up && !g_stop);
      if (up != last) {
        Log(up ? LogLevel::kInfo : LogLevel::kWarning,
            up ? "the job store answers again: ready" : "the job store does not answer: not ready");
      }
      last = up;
      readiness_cv.wait_for(lock, std::chrono::seconds(5), [&] { return readiness_stop; });
    }
  });
  if (!config.port_file.empty()) {
    // Serving matters more than the file (a full disk still serves reads): said, not fatal.
    if (auto s = WriteFileAtomic(config.port_file, ports); !s.ok()) {
      Log(LogLevel::kWarning, "--port-file not written: " + std::string(s.message()));
    }
  }
  Log(LogLevel::kInfo,
      "listening on port " + std::to_string(port) + " (data " + config.data_dir + ", " +
          std::to_string(config.jobs.workers) + " workers, " +
          (config.tls.enabled() ? (config.tls.client_ca_file.empty() ? "TLS" : "mutual TLS")
                                : "plaintext") +
          ")");

  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  Log(LogLevel::kInfo, "shutting down: draining for up to 5 s");
  server->GetHealthCheckService()->SetServingStatus(false);
  {
    std::lock_guard<std::mutex> lock(readiness_mu);
    readiness_stop = true;
  }
  readiness_cv.notify_all();
  readiness.join();
  server->GetHealthCheckService()->SetServingStatus("readiness", false);
  stopping = true;
  jobs.Shutdown();
  // Calls in flight get up to 5 s to finish; idle connections do not hold the exit (gRPC's
  // Shutdown would wait on them until its deadline).
  const auto drain_until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (InFlightRpcs() > 0 && std::chrono::steady_clock::now() < drain_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  models.Shutdown();
  metrics_http.Stop();
  return 0;
}

}  // namespace covplan::server
