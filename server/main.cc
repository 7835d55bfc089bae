// covplan-server: the gRPC service over a data directory (server/serve.h), and the token admin
// commands (server/token_admin.h). This file declares the flags; every flag can also come from
// the environment (COVPLAN_SERVER_ + its name in capitals, e.g. COVPLAN_SERVER_WORKERS), for
// containers and Kubernetes ConfigMaps; a flag given on the command line wins.
//
//   covplan-server --listen 127.0.0.1:50051 --data-dir DIR [--workers N] [--cache-bytes B]
//                  [--metrics-listen HOST:PORT] [--log-format human|json]
//                  [--tls-cert PEM --tls-key PEM [--tls-client-ca PEM]]
//   covplan-server token create --project P [--label L] | list [--project P] | revoke ID
//                  --data-dir DIR
#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <cstdio>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "core/util/huge_pages.h"
#include "server/log.h"
#include "server/serve.h"
#include "server/server_config.h"
#include "server/tls.h"
#include "server/token_admin.h"

namespace covplan::server {
namespace {

// covplan-convert beside this executable (installed, or in the build tree), else from PATH.
std::string DefaultConverterBinary() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path beside = fs::read_symlink("/proc/self/exe", ec).parent_path() / "covplan-convert";
  return fs::exists(beside, ec) ? beside.string() : "covplan-convert";
}

void AddServeFlags(CLI::App& app, ServerConfig& c) {
  ModelManagerOptions& mo = c.models;
  mo.converter_binary = DefaultConverterBinary();
  app.add_option("--listen", c.listen, "address to serve on (host:port)")->capture_default_str();
  app.add_option("--data-dir", c.data_dir, "folder for the job store, uploads and bundles")
      ->required();
  app.add_option("--store", c.store,
                 "the job store: a PostgreSQL URI postgres://user@host:port/db (libpq's PG* "
                 "variables such as PGPASSWORD apply) or a SQLite file; default "
                 "<data-dir>/covplan.sqlite");
  app.add_option("--replica-id", c.jobs.replica_id,
                 "this replica's name among those sharing a PostgreSQL store (default "
                 "<hostname>-<pid>-<random>)");
  app.add_option("--job-lease-seconds", c.jobs.lease_s,
                 "how long a replica's claim on a running job lasts unrenewed: a replica that "
                 "dies has its jobs taken over after this")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 3600.0));
  app.add_option("--workers", c.jobs.workers, "planning jobs run at once")->capture_default_str();
  app.add_option("--queue", c.jobs.queue_capacity,
                 "jobs that may wait; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--cache-bytes", mo.cache_bytes, "in-memory bundle cache size")
      ->capture_default_str();
  app.add_option("--max-upload-bytes", c.service.max_upload_bytes, "largest model upload")
      ->capture_default_str();
  app.add_option("--max-project-bytes", c.service.max_project_bytes,
                 "bytes of uploads one project may store (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-models-per-project", c.service.max_models_per_project,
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
  app.add_option("--max-jobs-per-project", c.jobs.max_jobs_per_project,
                 "queued + running jobs a project may have; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-candidate-target-pairs", c.jobs.max_candidate_target_pairs,
                 "largest plan: candidates x target points within the sensor's range of one "
                 "(estimated); larger are RESOURCE_EXHAUSTED; 0 = no limit")
      ->capture_default_str();
  app.add_option("--max-rpc-threads", c.max_rpc_threads,
                 "threads for calls in flight (each upload and robot stream holds one); more "
                 "calls are RESOURCE_EXHAUSTED")
      ->check(CLI::Range(16, 100000))
      ->capture_default_str();
  app.add_option("--max-sessions", c.sessions.max_sessions,
                 "robot sessions held in memory at once; more are RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-sessions-per-project", c.sessions.max_sessions_per_project,
                 "robot sessions one project may hold in memory")
      ->capture_default_str();
  app.add_option("--obstacle-ttl-seconds", c.sessions.obstacle_ttl_s,
                 "an obstacle a robot reported and did not see again for this long is dropped "
                 "(0: never)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--session-idle-seconds", c.session_idle_s,
                 "a robot session without updates this long leaves memory (saved; resumed from "
                 "the job store when the robot comes back)")
      ->capture_default_str();
  app.add_flag("--insecure-no-auth", c.insecure_no_auth,
               "serve without access tokens (local development only: every caller may act on "
               "every project)");
  app.add_option("--tls-cert", c.tls.cert_file,
                 "PEM certificate chain: serve gRPC over TLS (with --tls-key)");
  app.add_option("--tls-key", c.tls.key_file, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", c.tls.client_ca_file,
                 "PEM CA: clients must present a certificate it signed (mutual TLS)");
  app.add_option("--metrics-listen", c.metrics_listen,
                 "host:port for Prometheus metrics on HTTP GET /metrics (off when empty)");
  app.add_flag("--viewer", c.viewer,
               "serve the browser viewer and its token-checked /api/v1 routes on the "
               "--metrics-listen port (plain HTTP: bind it to loopback or put a TLS proxy in "
               "front)");
  app.add_option("--port-file", c.port_file,
                 "write the ports served on to this file once serving (\"grpc N\", \"metrics N\"): "
                 "for a --listen or --metrics-listen with port 0, the system's free ports");
  app.add_option("--log-format", c.log_format, "human or json (one JSON object per line)")
      ->capture_default_str();
}

// The `token` subcommands; each sets `command` when it is the one given.
CLI::App* AddTokenCommands(CLI::App& app, TokenCommand& command) {
  auto* token = app.add_subcommand("token", "issue, list or revoke project access tokens");
  token->require_subcommand(1);
  token->fallthrough();
  auto* create = token->add_subcommand("create", "issue a token for a project (printed once)");
  create->add_option("--project", command.project, "project id")->required();
  create->add_option("--label", command.label, "what the token is for (shown by list)");
  create->callback([&command] { command.action = TokenCommand::kCreate; });
  auto* list = token->add_subcommand("list", "list tokens (ids, never secrets)");
  list->add_option("--project", command.project, "only this project's");
  list->callback([&command] { command.action = TokenCommand::kList; });
  auto* revoke = token->add_subcommand("revoke", "revoke a token by its id");
  revoke->add_option("id", command.id, "token id (cvp_<id>_...)")->required();
  revoke->callback([&command] { command.action = TokenCommand::kRevoke; });
  for (auto* sub : {create, list, revoke}) sub->fallthrough();
  return token;
}

void BindFlagsToEnvironment(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    std::string name = option->get_name(false, true);
    if (name.rfind("--", 0) != 0) continue;
    std::string env = "COVPLAN_SERVER_";
    for (char ch : name.substr(2)) env += ch == '-' ? '_' : static_cast<char>(std::toupper(ch));
    option->envname(env);
  }
}

int Fail(int code, const absl::Status& status) {
  std::fprintf(stderr, "covplan-server: %s\n", std::string(status.message()).c_str());
  return code;
}

}  // namespace
}  // namespace covplan::server

int main(int argc, char** argv) {
  covplan::ReexecWithHugePages(argv);  // first: it may start the program again
  using namespace covplan::server;
  // The data folder holds other projects' models, plans and token hashes: files 0600, folders
  // 0700, whatever umask the server was started with.
  umask(077);
  CLI::App app{"covplan-server: the covplan planning service (gRPC)"};
  ServerConfig config;
  AddServeFlags(app, config);
  TokenCommand token_command;
  // Admin commands on the data directory (the server may be running: SQLite serialises).
  const CLI::App* token = AddTokenCommands(app, token_command);
  BindFlagsToEnvironment(app);
  CLI11_PARSE(app, argc, argv);
  auto format = ParseLogFormat(config.log_format);
  if (!format.ok()) return Fail(2, format.status());
  InitLogging(*format);

  // Checked before anything is opened, so a wrong flag changes nothing on disk.
  auto credentials = MakeServerCredentials(config.tls);
  if (!credentials.ok() && !token->parsed()) return Fail(2, credentials.status());
  const bool read_only = token->parsed() && token_command.action == TokenCommand::kList;
  if (!read_only) {
    if (auto s = PrepareDataDir(config.data_dir); !s.ok()) return Fail(1, s);
  }
  if (config.store.empty()) config.store = config.data_dir + "/covplan.sqlite";
  auto store = JobStore::Open(config.store);
  if (!store.ok()) {
    Log(LogLevel::kError, std::string(store.status().message()));
    return 1;
  }
  if (!token->parsed()) {
    Log(LogLevel::kInfo, absl::StrCat("job store: ", (*store)->description(), ", schema version ",
                                      (*store)->schema_version()));
  }
  if (token->parsed()) return RunTokenCommand(token_command, **store);
  return Serve(std::move(config), store->get(), *credentials);
}
