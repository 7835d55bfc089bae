# The job store's PostgreSQL backend talks libpq (libpq-dev).
find_package(PostgreSQL REQUIRED)

# covplan-server: gRPC adapters over the core. Generated gRPC headers are included by
# services.cc and main.cc only.
add_library(covplan_server_lib STATIC
  api_error.cc
  auth.cc
  execution_manager.cc
  job_manager.cc
  job_store.cc
  log.cc
  metrics.cc
  metrics_http.cc
  model_manager.cc
  page_token.cc
  resource_names.cc
  rpc_metrics_interceptor.cc
  serve.cc
  services.cc
  store/postgres_job_store.cc
  store/sqlite_job_store.cc
  tls.cc
  token_admin.cc
  viewer_http.cc
)
covplan_headers(covplan_server_lib PUBLIC server)
target_compile_options(covplan_server_lib PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_server_lib
  PUBLIC covplan_service_proto covplan_plan covplan_execution prometheus-cpp::core
  PRIVATE gRPC::grpc++_reflection nlohmann_json::nlohmann_json SQLite::SQLite3 PostgreSQL::PostgreSQL absl::cleanup absl::str_format spdlog::spdlog PkgConfig::HTTPLIB
  OpenSSL::Crypto)

add_executable(covplan-server main.cc)
target_compile_options(covplan-server PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan-server PRIVATE covplan_server_lib CLI11::CLI11)

# The converter the server runs per model, as a child process under limits.
add_executable(covplan-convert converter_main.cc)
target_compile_options(covplan-convert PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan-convert PRIVATE covplan_model CLI11::CLI11)
# The server finds its converter beside it: built with it.
add_dependencies(covplan-server covplan-convert)
