#include "server/rpc_metrics_interceptor.h"

#include <atomic>
#include <string>

#include "server/metrics.h"

namespace covplan::server {
namespace {

std::atomic<int64_t> g_in_flight{0};

const char* CodeName(grpc::StatusCode code) {
  static const char* kNames[] = {"OK",
                                 "CANCELLED",
                                 "UNKNOWN",
                                 "INVALID_ARGUMENT",
                                 "DEADLINE_EXCEEDED",
                                 "NOT_FOUND",
                                 "ALREADY_EXISTS",
                                 "PERMISSION_DENIED",
                                 "RESOURCE_EXHAUSTED",
                                 "FAILED_PRECONDITION",
                                 "ABORTED",
                                 "OUT_OF_RANGE",
                                 "UNIMPLEMENTED",
                                 "INTERNAL",
                                 "UNAVAILABLE",
                                 "DATA_LOSS",
                                 "UNAUTHENTICATED"};
  const int i = static_cast<int>(code);
  return i >= 0 && i <= 16 ? kNames[i] : "UNKNOWN";
}

class RpcMetricsInterceptor : public grpc::experimental::Interceptor {
 public:
  // gRPC makes one interceptor per call and destroys it when the call is done.
  explicit RpcMetricsInterceptor(grpc::experimental::ServerRpcInfo* info) {
    g_in_flight.fetch_add(1, std::memory_order_relaxed);
    method_ = info->method() != nullptr ? info->method() : "";
    if (!method_.empty() && method_[0] == '/') method_.erase(0, 1);
  }
  ~RpcMetricsInterceptor() override { g_in_flight.fetch_sub(1, std::memory_order_relaxed); }
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::StatusCode code = methods->GetSendStatus().error_code();
      // A method this server does not have is one label value, not one per name tried.
      const std::string method = code == grpc::StatusCode::UNIMPLEMENTED ? "unknown" : method_;
      Metrics::Global()
          .rpc_requests.Add({{"method", method}, {"code", CodeName(code)}})
          .Increment();
    }
    methods->Proceed();
  }

 private:
  std::string method_;
};

}  // namespace

int64_t InFlightRpcs() { return g_in_flight.load(std::memory_order_relaxed); }

grpc::experimental::Interceptor* RpcMetricsInterceptorFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  return new RpcMetricsInterceptor(info);
}

}  // namespace covplan::server
