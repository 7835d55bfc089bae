// A gRPC server interceptor that counts every finished call in
// covplan_rpc_requests_total{method, code} (method as "package.Service/Method", code as gRPC's
// status name), whichever service handles it, health checks included, and keeps the number of
// calls in flight (InFlightRpcs), so a shutdown can drain them without waiting on idle
// connections (gRPC's Shutdown waits for those until its deadline).
#ifndef COVPLAN_SERVER_RPC_METRICS_INTERCEPTOR_H_
#define COVPLAN_SERVER_RPC_METRICS_INTERCEPTOR_H_

#include <grpcpp/support/server_interceptor.h>

#include <cstdint>

namespace covplan::server {

// Calls started and not yet finished, over all services. Thread-safe.
int64_t InFlightRpcs();

class RpcMetricsInterceptorFactory : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_RPC_METRICS_INTERCEPTOR_H_
