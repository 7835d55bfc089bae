#include "server/api_error.h"

#include <algorithm>

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "core/util/utf8.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace covplan::server {
namespace {

constexpr char kTypePrefix[] = "type.googleapis.com/";

std::string TypeUrl(const google::protobuf::Message& m) {
  return kTypePrefix + m.GetDescriptor()->full_name();
}

std::vector<std::pair<std::string, std::string>>& ServerPaths() {
  static auto* paths = new std::vector<std::pair<std::string, std::string>>();
  return *paths;
}

// A character after which a '/' starts a path: the message's start, a space, a quote, a bracket.
bool PathMayStartAfter(char c) {
  return c == ' ' || c == '\'' || c == '"' || c == '(' || c == '[' || c == '=' || c == ':' ||
         c == ',' || c == '\n' || c == '\t';
}

bool PathChar(char c) {
  return c != ' ' && c != '\'' && c != '"' && c != ')' && c != ']' && c != ',' && c != '\n' &&
         c != '\t' && c != ';';
}

}  // namespace

absl::Status WithReason(absl::Status s, std::string_view reason,
                        const std::map<std::string, std::string>& metadata) {
  if (s.ok()) return s;
  google::rpc::ErrorInfo info;
  info.set_reason(std::string(reason));
  info.set_domain(kErrorDomain);
  for (const auto& [k, v] : metadata) (*info.mutable_metadata())[k] = v;
  s.SetPayload(TypeUrl(info), absl::Cord(info.SerializeAsString()));
  return s;
}

absl::Status WithField(absl::Status s, std::string_view field) {
  if (s.ok()) return s;
  google::rpc::BadRequest bad;
  auto* v = bad.add_field_violations();
  v->set_field(ToValidUtf8(std::string(field), 256));  // proto strings must be UTF-8
  v->set_description(ToValidUtf8(std::string(s.message())));
  s.SetPayload(TypeUrl(bad), absl::Cord(bad.SerializeAsString()));
  return s;
}

absl::Status FieldError(std::string_view field, std::string_view message, std::string_view reason) {
  return WithReason(WithField(absl::InvalidArgumentError(std::string(message)), field), reason);
}

absl::Status RequestIdReused(std::string_view field, const std::string& request_id,
                             const std::string& kind, const std::string& made,
                             const std::string& differs) {
  const std::string name(field);
  return WithReason(
      WithField(absl::AlreadyExistsError(absl::StrCat(
                    name, " '", request_id, "' was used for another request (", kind, " ", made,
                    ": ", differs,
                    "); a retry sends the same request again, a new request needs a new ", name)),
                field),
      "REQUEST_ID_REUSED", {{"request_id", request_id}, {kind, made}});
}

std::string ErrorReason(const absl::Status& s) {
  const auto payload = s.GetPayload(TypeUrl(google::rpc::ErrorInfo()));
  if (!payload) return "";
  google::rpc::ErrorInfo info;
  return info.ParseFromString(std::string(*payload)) ? info.reason() : "";
}

void SetServerPaths(const std::vector<std::pair<std::string, std::string>>& path_and_name) {
  auto& paths = ServerPaths();
  paths.clear();
  for (const auto& [path, name] : path_and_name) {
    // Absolute folders only: a relative one ("data") would match words of any message.
    if (path.size() > 1 && path[0] == '/') paths.push_back({path, name});
  }
  // Longest first, so a folder inside another is named for itself.
  std::stable_sort(paths.begin(), paths.end(),
                   [](const auto& a, const auto& b) { return a.first.size() > b.first.size(); });
}

std::string RedactPaths(std::string message) {
  for (const auto& [path, name] : ServerPaths()) {
    for (size_t at = 0; (at = message.find(path, at)) != std::string::npos; at += name.size()) {
      message.replace(at, path.size(), name);
    }
  }
  // Any other absolute path of two or more parts: "/x/y".
  for (size_t i = 0; i < message.size(); ++i) {
    if (message[i] != '/' || (i > 0 && !PathMayStartAfter(message[i - 1]))) continue;
    size_t end = i + 1;
    int slashes = 1;
    while (end < message.size() && PathChar(message[end])) slashes += message[end++] == '/';
    if (slashes < 2 || end == i + 1 || message[i + 1] == '/') continue;
    constexpr std::string_view kHidden = "<server path>";
    message.replace(i, end - i, kHidden);
    i += kHidden.size() - 1;
  }
  return message;
}

grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  // A message may echo a request's names; gRPC sends it as metadata, whose size is limited.
  constexpr size_t kMaxMessageBytes = 1024;
  const std::string message = ToValidUtf8(RedactPaths(std::string(s.message())), kMaxMessageBytes);
  google::rpc::Status status;
  status.set_code(static_cast<int>(s.code()));
  status.set_message(message);
  bool has_reason = false;
  s.ForEachPayload([&](absl::string_view type_url, const absl::Cord& value) {
    const std::string url(type_url);
    if (url.rfind(kTypePrefix, 0) != 0) return;
    auto* any = status.add_details();
    any->set_type_url(url);
    any->set_value(std::string(value));
    google::rpc::BadRequest bad;
    if (url == TypeUrl(bad) && bad.ParseFromString(std::string(value))) {
      // Its descriptions are messages too: the same care (paths, UTF-8, size).
      for (auto& v : *bad.mutable_field_violations()) {
        v.set_description(ToValidUtf8(RedactPaths(v.description()), kMaxMessageBytes));
        v.set_field(ToValidUtf8(v.field(), 256));
      }
      any->set_value(bad.SerializeAsString());
    }
    has_reason = has_reason || url == TypeUrl(google::rpc::ErrorInfo());
  });
  if (!has_reason) {
    google::rpc::ErrorInfo info;
    info.set_reason(absl::StatusCodeToString(s.code()));
    info.set_domain(kErrorDomain);
    status.add_details()->PackFrom(info);
  }
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), message, status.SerializeAsString());
}

grpc::Status ApiError(grpc::StatusCode code, std::string_view message, std::string_view reason,
                      std::string_view field) {
  absl::Status s(static_cast<absl::StatusCode>(code), std::string(message));
  if (!field.empty()) s = WithField(std::move(s), field);
  return ToGrpc(WithReason(std::move(s), reason));
}

}  // namespace covplan::server
