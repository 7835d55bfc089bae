// covplan-server: the gRPC service (ModelService, PlanningService, grpc.health.v1.Health,
// server reflection) over a data directory: SQLite job store, uploads, bundle cache.
//
//   covplan-server --listen 127.0.0.1:50051 --data-dir DIR [--workers N] [--cache-bytes B]
//
// SIGTERM/SIGINT: health goes NOT_SERVING, new work is refused, running jobs are cancelled,
// the server drains for up to 5 s and exits 0.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "server/services.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

std::string DefaultCovplanBinary() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& p :
       {exe.parent_path() / "covplan", exe.parent_path().parent_path() / "client" / "covplan"}) {
    if (fs::exists(p, ec)) return p.string();
  }
  return "covplan";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"covplan-server: the covplan planning service (gRPC)"};
  std::string listen = "127.0.0.1:50051", data_dir;
  int workers = 2;
  size_t queue = 64;
  uint64_t cache_bytes = 4ull << 30, max_upload = 512ull << 20;
  double conversion_timeout = 900;
  covplan::server::ModelManagerOptions mo;
  mo.covplan_binary = DefaultCovplanBinary();
  app.add_option("--listen", listen, "address to serve on (host:port)")->capture_default_str();
  app.add_option("--data-dir", data_dir, "folder for the job store, uploads and bundles")
      ->required();
  app.add_option("--workers", workers, "planning jobs run at once")->capture_default_str();
  app.add_option("--queue", queue, "jobs that may wait; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--cache-bytes", cache_bytes, "in-memory bundle cache size")
      ->capture_default_str();
  app.add_option("--max-upload-bytes", max_upload, "largest model upload")->capture_default_str();
  app.add_option("--conversion-timeout", conversion_timeout, "seconds a conversion may take")
      ->capture_default_str();
  app.add_option("--covplan-bin", mo.covplan_binary, "the covplan executable for conversions")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  std::error_code ec;
  std::filesystem::create_directories(data_dir, ec);
  auto store = covplan::server::JobStore::Open(data_dir + "/covplan.sqlite");
  if (!store.ok()) {
    std::fprintf(stderr, "covplan-server: %s\n", std::string(store.status().message()).c_str());
    return 1;
  }
  mo.data_dir = data_dir;
  mo.cache_bytes = cache_bytes;
  mo.conversion_timeout_s = conversion_timeout;
  covplan::server::ModelManager models(store->get(), mo);
  covplan::server::JobManager jobs(store->get(), &models, workers, queue);
  std::atomic<bool> stopping{false};
  covplan::server::ModelServiceImpl model_service(&models, {max_upload});
  covplan::server::PlanningServiceImpl planning_service(&jobs, store->get(), &stopping);
  covplan::server::ExecutionManager sessions(store->get(), &models);
  covplan::server::ExecutionServiceImpl execution_service(&sessions);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(listen, grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(16 << 20);
  builder.SetMaxSendMessageSize(64 << 20);
  // Robots ping every 20 s to keep streams alive through NAT; accept that.
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  builder.RegisterService(&model_service);
  builder.RegisterService(&planning_service);
  builder.RegisterService(&execution_service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    std::fprintf(stderr, "covplan-server: cannot listen on %s\n", listen.c_str());
    return 1;
  }
  server->GetHealthCheckService()->SetServingStatus(true);
  std::printf("covplan-server listening on port %d (data %s)\n", port, data_dir.c_str());
  std::fflush(stdout);

  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::printf("covplan-server: shutting down\n");
  server->GetHealthCheckService()->SetServingStatus(false);
  stopping = true;
  jobs.Shutdown();
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
  models.Shutdown();
  return 0;
}
