// MetricsHttpServer: serves Metrics::Global() as Prometheus text on GET /metrics (and a plain
// "ok" on GET /healthz for load balancers that speak only HTTP), with cpp-httplib on a thread
// of its own, and whatever routes the caller adds (the viewer, viewer_http.h). Separate from the
// gRPC port so scraping never competes with planning calls.
#ifndef COVPLAN_SERVER_METRICS_HTTP_H_
#define COVPLAN_SERVER_METRICS_HTTP_H_

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace httplib {
class Server;
}

namespace covplan::server {

class MetricsHttpServer {
 public:
  MetricsHttpServer();
  ~MetricsHttpServer();
  // Listens on host:port (port 0: any free one) and returns the port. `routes` adds handlers
  // before the server listens.
  absl::StatusOr<int> Start(const std::string& address,
                            const std::function<void(httplib::Server&)>& routes = {});
  void Stop();

 private:
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_METRICS_HTTP_H_
