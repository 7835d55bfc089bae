// covplan-server: the gRPC service (ModelService, PlanningService, grpc.health.v1.Health,
// server reflection) over a data directory: SQLite job store, uploads, bundle cache.
//
//   covplan-server --listen 127.0.0.1:50051 --data-dir DIR [--workers N] [--cache-bytes B]
//                  [--metrics-listen HOST:PORT] [--log-format human|json]
//                  [--tls-cert PEM --tls-key PEM [--tls-client-ca PEM]]
//   (or the same from COVPLAN_SERVER_LISTEN, COVPLAN_SERVER_DATA_DIR, ...)
//
// SIGTERM/SIGINT: health goes NOT_SERVING, new work is refused, running jobs are cancelled,
// the server drains for up to 5 s and exits 0.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "core/util/file_io.h"
#include "server/auth.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/metrics_http.h"
#include "server/resource_names.h"
#include "server/rpc_metrics_interceptor.h"
#include "server/services.h"
#include "server/tls.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

// covplan-convert beside this executable (installed, or in the build tree), else from PATH.
std::string DefaultConverterBinary() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path beside = fs::read_symlink("/proc/self/exe", ec).parent_path() / "covplan-convert";
  return fs::exists(beside, ec) ? beside.string() : "covplan-convert";
}

}  // namespace

int main(int argc, char** argv) {
  // The data folder holds other projects' models, plans and token hashes: files 0600, folders
  // 0700, whatever umask the server was started with.
  umask(077);
  CLI::App app{"covplan-server: the covplan planning service (gRPC)"};
  std::string listen = "127.0.0.1:50051", data_dir;
  int workers = 2;
  size_t queue = 64;
  uint64_t cache_bytes = 4ull << 30, max_upload = 512ull << 20;
  covplan::server::ModelManagerOptions mo;
  mo.converter_binary = DefaultConverterBinary();
  app.add_option("--listen", listen, "address to serve on (host:port)")->capture_default_str();
  app.add_option("--data-dir", data_dir, "folder for the job store, uploads and bundles")
      ->required();
  app.add_option("--workers", workers, "planning jobs run at once")->capture_default_str();
  app.add_option("--queue", queue, "jobs that may wait; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--cache-bytes", cache_bytes, "in-memory bundle cache size")
      ->capture_default_str();
  app.add_option("--max-upload-bytes", max_upload, "largest model upload")->capture_default_str();
  covplan::server::ServiceLimits service_limits;
  app.add_option("--max-project-bytes", service_limits.max_project_bytes,
                 "bytes of uploads one project may store (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-models-per-project", service_limits.max_models_per_project,
                 "models one project may keep (0: no limit)")
      ->capture_default_str();
  app.add_option("--conversion-timeout", mo.conversion_timeout_s,
                 "seconds a conversion may take, plus --conversion-seconds-per-mb for each MB "
                 "of the upload")
      ->capture_default_str();
  app.add_option("--conversion-seconds-per-mb", mo.conversion_seconds_per_mb,
                 "seconds a conversion may take longer for each MB of the upload")
      ->capture_default_str();
  app.add_option("--conversion-timeout-max", mo.conversion_timeout_max_s,
                 "seconds no conversion may take longer than")
      ->capture_default_str();
  app.add_option("--converter-bin", mo.converter_binary, "the covplan-convert executable")
      ->capture_default_str();
  app.add_option("--max-triangles", mo.max_triangles,
                 "largest model (triangles) a conversion accepts")
      ->capture_default_str();
  app.add_option("--max-target-points", mo.max_target_points,
                 "largest target (points) a conversion accepts")
      ->capture_default_str();
  app.add_option("--converters", mo.converters,
                 "conversions that run at once (each a child process); projects take turns")
      ->check(CLI::Range(1, 64));
  app.add_option("--conversion-memory-bytes", mo.conversion_memory_bytes,
                 "memory one conversion may write to (RLIMIT_DATA of the converter)")
      ->capture_default_str();
  app.add_option("--conversion-address-space-bytes", mo.conversion_address_space_bytes,
                 "address space of one conversion, reserved mappings too (RLIMIT_AS; the IFC "
                 "reader's WebAssembly memory reserves about 10 GB)")
      ->capture_default_str();
  app.add_option("--conversion-stack-bytes", mo.conversion_stack_bytes,
                 "stack of the converter's threads (RLIMIT_STACK)")
      ->capture_default_str();
  covplan::server::JobLimits job_limits;
  app.add_option("--max-jobs-per-project", job_limits.max_jobs_per_project,
                 "queued + running jobs a project may have; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-candidate-target-pairs", job_limits.max_candidate_target_pairs,
                 "largest plan: candidates x target points; larger are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  int max_rpc_threads = 2000;
  app.add_option("--max-rpc-threads", max_rpc_threads,
                 "threads for calls in flight (each upload and robot stream holds one); more "
                 "calls are RESOURCE_EXHAUSTED")
      ->check(CLI::Range(16, 100000))
      ->capture_default_str();
  covplan::server::SessionLimits session_limits;
  app.add_option("--max-sessions", session_limits.max_sessions,
                 "robot sessions held in memory at once; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-sessions-per-project", session_limits.max_sessions_per_project,
                 "robot sessions one project may hold in memory")
      ->capture_default_str();
  app.add_option("--obstacle-ttl-seconds", session_limits.obstacle_ttl_s,
                 "an obstacle a robot reported and did not see again for this long is dropped "
                 "(0: never)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  double session_idle_s = 600;
  app.add_option("--session-idle-seconds", session_idle_s,
                 "a robot session without updates this long leaves memory (saved; resumed from "
                 "the job store when the robot comes back)")
      ->capture_default_str();
  bool insecure_no_auth = false;
  app.add_flag("--insecure-no-auth", insecure_no_auth,
               "serve without access tokens (local development only: every caller may act on "
               "every project)");
  covplan::server::TlsFiles tls;
  app.add_option("--tls-cert", tls.cert_file,
                 "PEM certificate chain: serve gRPC over TLS (with --tls-key)");
  app.add_option("--tls-key", tls.key_file, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", tls.client_ca_file,
                 "PEM CA: clients must present a certificate it signed (mutual TLS)");
  std::string metrics_listen, log_format = "human";
  app.add_option("--metrics-listen", metrics_listen,
                 "host:port for Prometheus metrics on HTTP GET /metrics (off when empty)");
  app.add_option("--log-format", log_format, "human or json (one JSON object per line)")
      ->capture_default_str();
  // Admin commands on the data directory (the server may be running: SQLite serialises).
  auto* token = app.add_subcommand("token", "issue, list or revoke project access tokens");
  token->require_subcommand(1);
  token->fallthrough();
  std::string token_project, token_label, token_id;
  auto* token_create =
      token->add_subcommand("create", "issue a token for a project (printed once)");
  token_create->add_option("--project", token_project, "project id")->required();
  token_create->add_option("--label", token_label, "what the token is for (shown by list)");
  token_create->fallthrough();
  auto* token_list = token->add_subcommand("list", "list tokens (ids, never secrets)");
  token_list->add_option("--project", token_project, "only this project's");
  token_list->fallthrough();
  auto* token_revoke = token->add_subcommand("revoke", "revoke a token by its id");
  token_revoke->add_option("id", token_id, "token id (cvp_<id>_...)")->required();
  token_revoke->fallthrough();
  // Every flag can also come from the environment (COVPLAN_SERVER_ + its name in capitals,
  // e.g. COVPLAN_SERVER_WORKERS), for containers and Kubernetes ConfigMaps; a flag given on
  // the command line wins.
  for (CLI::Option* option : app.get_options()) {
    std::string name = option->get_name(false, true);
    if (name.rfind("--", 0) != 0) continue;
    std::string env = "COVPLAN_SERVER_";
    for (char c : name.substr(2)) env += c == '-' ? '_' : static_cast<char>(std::toupper(c));
    option->envname(env);
  }
  CLI11_PARSE(app, argc, argv);
  auto format = covplan::server::ParseLogFormat(log_format);
  if (!format.ok()) {
    std::fprintf(stderr, "covplan-server: %s\n", std::string(format.status().message()).c_str());
    return 2;
  }
  covplan::server::InitLogging(*format);
  job_limits.workers = workers;
  job_limits.queue_capacity = queue;
  using covplan::server::Log;
  using covplan::server::LogLevel;

  // Checked before anything is opened, so a wrong flag changes nothing on disk.
  auto credentials = covplan::server::MakeServerCredentials(tls);
  if (!credentials.ok() && !token->parsed()) {
    std::fprintf(stderr, "covplan-server: %s\n",
                 std::string(credentials.status().message()).c_str());
    return 2;
  }

  std::error_code ec;
  std::filesystem::create_directories(data_dir, ec);
  // A read-only or full data folder is said at start, in its words, not as SQLite's "unable to
  // open database file" or a first upload's failure.
  if (!token_list->parsed()) {
    const std::string probe = data_dir + "/.covplan-write-check";
    auto written = covplan::WriteFileAtomic(probe, "ok\n");
    // Writable by its permissions, with a store already, yet the probe fails: a full disk.
    // The server serves what it has (models, plans, sessions' reads); writes fail clearly
    // until there is room.
    if (!written.ok() && access(data_dir.c_str(), W_OK) == 0 &&
        std::filesystem::exists(data_dir + "/covplan.sqlite", ec)) {
      Log(LogLevel::kWarning,
          "the data directory " + data_dir + " cannot be written now (" +
              std::string(written.message()) +
              "): serving reads; uploads and jobs fail until the disk has room");
    } else if (!written.ok()) {
      std::fprintf(stderr,
                   "covplan-server: the data directory %s is not writable (%s); the server keeps "
                   "its job store, uploads and bundles there\n",
                   data_dir.c_str(), std::string(written.message()).c_str());
      return 1;
    }
    std::filesystem::remove(probe, ec);
  }
  auto store = covplan::server::JobStore::Open(data_dir + "/covplan.sqlite");
  if (!store.ok()) {
    Log(LogLevel::kError, std::string(store.status().message()));
    return 1;
  }
  if (token->parsed()) {
    covplan::server::JobStore* s = store->get();
    if (token_create->parsed()) {
      if (!covplan::server::ValidProjectId(token_project)) {
        std::fprintf(stderr,
                     "covplan-server: --project must be 1-63 letters, digits, '-' or '_'\n");
        return 2;
      }
      auto issued = covplan::server::IssueToken(s, token_project, token_label);
      if (!issued.ok()) {
        std::fprintf(stderr, "covplan-server: %s\n",
                     std::string(issued.status().message()).c_str());
        return 1;
      }
      std::printf("%s\n", issued->token.c_str());  // the only time the secret is shown
      std::fprintf(stderr, "token %s for project %s; keep it secret, it is not stored\n",
                   issued->id.c_str(), token_project.c_str());
      return 0;
    }
    if (token_list->parsed()) {
      for (const auto& t : s->ListTokens(token_project)) {
        std::printf("%s  %s  %s%s\n", t.id.c_str(), t.project.c_str(),
                    t.revoked ? "REVOKED" : "active",
                    t.label.empty() ? "" : ("  " + t.label).c_str());
      }
      return 0;
    }
    std::string id = token_id;
    if (id.rfind("cvp_", 0) == 0) id = id.substr(4, 16);  // a whole token names its id
    if (auto st = s->RevokeToken(id); !st.ok()) {
      std::fprintf(stderr, "covplan-server: %s\n", std::string(st.message()).c_str());
      return 1;
    }
    std::printf("revoked %s\n", id.c_str());
    return 0;
  }
  mo.data_dir = data_dir;
  mo.cache_bytes = cache_bytes;
  covplan::server::ModelManager models(store->get(), mo);
  covplan::server::JobManager jobs(store->get(), &models, job_limits);
  std::atomic<bool> stopping{false};
  covplan::server::Authorizer auth(store->get(), !insecure_no_auth);
  if (insecure_no_auth) {
    Log(LogLevel::kWarning,
        "--insecure-no-auth: no access tokens are checked, every caller may read and change every "
        "project; for local development only");
  }
  service_limits.max_upload_bytes = max_upload;
  covplan::server::ModelServiceImpl model_service(&models, service_limits, &auth);
  covplan::server::PlanningServiceImpl planning_service(&jobs, store->get(), &stopping, &auth);
  covplan::server::ExecutionManager sessions(store->get(), &models, session_idle_s, session_limits);
  covplan::server::ExecutionServiceImpl execution_service(&sessions, &auth);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(listen, *credentials, &port);
  builder.SetMaxReceiveMessageSize(16 << 20);
  builder.SetMaxSendMessageSize(64 << 20);
  // Robots ping every 20 s to keep streams alive through NAT; accept that.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // The synchronous server holds a thread per call in flight (an upload, a robot's stream):
  // past the quota, new calls are RESOURCE_EXHAUSTED instead of new threads.
  grpc::ResourceQuota quota("covplan-server");
  quota.SetMaxThreads(max_rpc_threads);
  builder.SetResourceQuota(quota);
  builder.RegisterService(&model_service);
  builder.RegisterService(&planning_service);
  builder.RegisterService(&execution_service);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(std::make_unique<covplan::server::RpcMetricsInterceptorFactory>());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    Log(LogLevel::kError,
        "cannot listen on " + listen +
            (tls.enabled() ? " (TLS: does --tls-key belong to --tls-cert?)" : ""));
    return 1;
  }
  auto& metrics = covplan::server::Metrics::Global();
  covplan::server::JobStore* job_store = store->get();
  metrics.AddCollector([job_store, &models, &sessions](covplan::server::Metrics& m) {
    const auto counts = job_store->CountJobsByState();
    for (int s = covplan::v1::Job::QUEUED; s <= covplan::v1::Job::CANCELLED; ++s) {
      if (!covplan::v1::Job::State_IsValid(s)) continue;
      const auto state = static_cast<covplan::v1::Job::State>(s);
      const auto it = counts.find(state);
      m.Set("covplan_jobs", {{"state", covplan::v1::Job::State_Name(state)}},
            it == counts.end() ? 0.0 : static_cast<double>(it->second));
    }
    m.Set("covplan_model_cache_bytes", {}, static_cast<double>(models.cache_bytes()));
    m.Set("covplan_execution_sessions", {}, static_cast<double>(sessions.session_count()));
  });
  covplan::server::MetricsHttpServer metrics_http;
  if (!metrics_listen.empty()) {
    auto metrics_port = metrics_http.Start(metrics_listen);
    if (!metrics_port.ok()) {
      Log(LogLevel::kError, std::string(metrics_port.status().message()));
      return 1;
    }
    Log(LogLevel::kInfo, "metrics on http://" +
                             metrics_listen.substr(0, metrics_listen.rfind(':')) + ":" +
                             std::to_string(*metrics_port) + "/metrics");
  }
  server->GetHealthCheckService()->SetServingStatus(true);
  Log(LogLevel::kInfo,
      "listening on port " + std::to_string(port) + " (data " + data_dir + ", " +
          std::to_string(workers) + " workers, " +
          (tls.enabled() ? (tls.client_ca_file.empty() ? "TLS" : "mutual TLS") : "plaintext") +
          ")");

  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  Log(LogLevel::kInfo, "shutting down: draining for up to 5 s");
  server->GetHealthCheckService()->SetServingStatus(false);
  stopping = true;
  jobs.Shutdown();
  // Calls in flight get up to 5 s to finish; idle connections do not hold the exit (gRPC's
  // Shutdown would wait on them until its deadline).
  const auto drain_until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (covplan::server::InFlightRpcs() > 0 && std::chrono::steady_clock::now() < drain_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  models.Shutdown();
  metrics_http.Stop();
  return 0;
}
