// ServerConfig: everything covplan-server is told at start (its flags, or COVPLAN_SERVER_*
// environment variables: server/main.cc declares them), handed to Serve (server/serve.h).
#ifndef COVPLAN_SERVER_SERVER_CONFIG_H_
#define COVPLAN_SERVER_SERVER_CONFIG_H_

#include <cstdint>
#include <string>

#include "server/execution_manager.h"
#include "server/job_manager.h"
#include "server/model_manager.h"
#include "server/services.h"
#include "server/tls.h"

namespace covplan::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir;
  // The job store (server/job_store.h): empty for the SQLite file <data_dir>/covplan.sqlite, a
  // SQLite file's path, or a PostgreSQL URI "postgres://user@host:port/db".
  std::string store;
  ModelManagerOptions models;  // its data_dir is set by Serve
  ServiceLimits service;
  JobLimits jobs;
  SessionLimits sessions;
  double session_idle_s = 600;
  int max_rpc_threads = 2000;
  bool insecure_no_auth = false;
  TlsFiles tls;
  std::string metrics_listen;  // empty: no metrics endpoint
  // The browser viewer on the metrics port (viewer_http.h): off unless asked for, since that
  // port is plain HTTP and the viewer's API carries project tokens.
  bool viewer = false;
  // Written once the server serves: "grpc <port>\n" and, with metrics, "metrics <port>\n", the
  // ports it listens on (for an address with port 0, the ones the system picked).
  std::string port_file;
  std::string log_format = "human";
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_SERVER_CONFIG_H_
