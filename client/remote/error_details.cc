#include "client/remote/error_details.h"

#include "absl/strings/cord.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace covplan::remote {
namespace {

template <typename M>
bool Detail(const absl::Status& s, M* out) {
  const auto payload = s.GetPayload("type.googleapis.com/" + M::descriptor()->full_name());
  return payload && out->ParseFromString(std::string(*payload));
}

}  // namespace

absl::Status FromGrpc(const grpc::Status& s) {
  if (s.ok()) return absl::OkStatus();
  absl::Status out(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
  google::rpc::Status details;
  if (!s.error_details().empty() && details.ParseFromString(s.error_details())) {
    for (const auto& any : details.details())
      out.SetPayload(any.type_url(), absl::Cord(any.value()));
  }
  return out;
}

std::string ErrorReason(const absl::Status& s) {
  google::rpc::ErrorInfo info;
  return Detail(s, &info) ? info.reason() : "";
}

std::string ErrorDomain(const absl::Status& s) {
  google::rpc::ErrorInfo info;
  return Detail(s, &info) ? info.domain() : "";
}

std::map<std::string, std::string> ErrorMetadata(const absl::Status& s) {
  google::rpc::ErrorInfo info;
  if (!Detail(s, &info)) return {};
  return {info.metadata().begin(), info.metadata().end()};
}

std::vector<std::string> ErrorFields(const absl::Status& s) {
  google::rpc::BadRequest bad;
  std::vector<std::string> out;
  if (Detail(s, &bad)) {
    for (const auto& v : bad.field_violations()) out.push_back(v.field());
  }
  return out;
}

}  // namespace covplan::remote
