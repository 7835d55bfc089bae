#include "server/auth.h"

#include <openssl/crypto.h>
#include <openssl/rand.h>

#include <chrono>

#include "absl/strings/escaping.h"
#include "core/util/sha256.h"
#include "server/api_error.h"
#include "server/log.h"

namespace covplan::server {
namespace {

std::string RandomHex(size_t bytes) {
  std::string raw(bytes, '\0');
  if (RAND_bytes(reinterpret_cast<unsigned char*>(raw.data()), static_cast<int>(bytes)) != 1) {
    return "";
  }
  return absl::BytesToHexString(raw);
}

// "cvp_<16 hex>_<64 hex>" -> id, secret; false for anything else.
bool ParseToken(const std::string& token, std::string* id, std::string* secret) {
  if (token.size() != 4 + 16 + 1 + 64 || token.compare(0, 4, "cvp_") != 0 || token[20] != '_') {
    return false;
  }
  *id = token.substr(4, 16);
  *secret = token.substr(21);
  return true;
}

}  // namespace

absl::StatusOr<IssuedToken> IssueToken(JobStore* store, const std::string& project,
                                       const std::string& label) {
  IssuedToken issued;
  issued.id = RandomHex(8);
  const std::string secret = RandomHex(32);
  if (issued.id.empty() || secret.empty()) {
    return absl::InternalError("no random bytes for a token (OpenSSL RAND_bytes failed)");
  }
  TokenRecord record;
  record.id = issued.id;
  record.project = project;
  record.secret_sha256 = Sha256Hex(secret);
  record.label = label;
  record.created_unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
  if (auto s = store->PutToken(record); !s.ok()) return s;
  issued.token = "cvp_" + issued.id + "_" + secret;
  return issued;
}

grpc::Status Authorizer::Check(const grpc::ServerContext& ctx, const std::string& project) const {
  if (!required_) return grpc::Status::OK;
  const auto& metadata = ctx.client_metadata();
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) return CheckAuthorization(nullptr, project, ctx.peer());
  const std::string value(it->second.data(), it->second.size());
  return CheckAuthorization(&value, project, ctx.peer());
}

grpc::Status Authorizer::CheckAuthorization(const std::string* authorization,
                                            const std::string& project,
                                            const std::string& peer) const {
  if (!required_) return grpc::Status::OK;
  // Each refusal leaves an audit line: what failed, the peer, the token's id (never its secret).
  const auto deny = [&](grpc::StatusCode code, const std::string& message,
                        const std::string& token_id, std::string_view reason) {
    Log(LogLevel::kWarning,
        "authentication failed (" +
            std::string(code == grpc::StatusCode::PERMISSION_DENIED ? "PERMISSION_DENIED"
                                                                    : "UNAUTHENTICATED") +
            "): " + message + "; peer " + peer + (token_id.empty() ? "" : ", token id " + token_id),
        project);
    return ApiError(code, message, reason);
  };
  if (authorization == nullptr) {
    return deny(grpc::StatusCode::UNAUTHENTICATED,
                "this server needs 'authorization: Bearer <token>' metadata (a project token "
                "from `covplan-server token create`)",
                "", "TOKEN_MISSING");
  }
  const std::string& value = *authorization;
  std::string id, secret;
  if (value.rfind("Bearer ", 0) != 0 || !ParseToken(value.substr(7), &id, &secret)) {
    return deny(grpc::StatusCode::UNAUTHENTICATED,
                "the authorization metadata is not a covplan token", "", "TOKEN_MALFORMED");
  }
  auto record = store_->GetToken(id);
  if (!record.ok() && !absl::IsNotFound(record.status())) {  // the store, not the token
    Log(LogLevel::kWarning, "cannot check a token: " + std::string(record.status().message()),
        project);
    return ApiError(grpc::StatusCode::UNAVAILABLE,
                    "the job store cannot be reached to check the token; retry",
                    "STORE_UNAVAILABLE");
  }
  const std::string hash = Sha256Hex(secret);
  // Constant-time compare of equal-length hex digests; unknown ids compare against a dummy.
  const std::string expected = record.ok() ? record->secret_sha256 : std::string(64, '0');
  const bool match = expected.size() == hash.size() &&
                     CRYPTO_memcmp(expected.data(), hash.data(), hash.size()) == 0;
  if (!record.ok() || !match || record->revoked) {
    return deny(grpc::StatusCode::UNAUTHENTICATED, "the token is unknown or revoked", id,
                "TOKEN_UNKNOWN_OR_REVOKED");
  }
  if (record->project != project) {
    return deny(grpc::StatusCode::PERMISSION_DENIED,
                "the token is not for project '" + project + "'", id, "TOKEN_WRONG_PROJECT");
  }
  return grpc::Status::OK;
}

}  // namespace covplan::server
