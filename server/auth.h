// Access control: per-project bearer tokens. A client sends `authorization: Bearer <token>`
// metadata; every RPC on a project's resources checks that the token is valid, not revoked,
// and issued for that project: no token or a bad one is UNAUTHENTICATED, a token of another
// project PERMISSION_DENIED (whether or not the resource exists, so nothing leaks across
// projects). Health checks and reflection need no token.
//
// Tokens are `cvp_<id>_<secret>`: the id (public) names the token for listing and revoking;
// only sha256(secret) is stored, and compared in constant time. They are issued by the admin
// command `covplan-server token create`, which works on the data directory directly.
// `--insecure-no-auth` turns the checks off for local development (the server warns).
// Nothing here logs a token.
#ifndef COVPLAN_SERVER_AUTH_H_
#define COVPLAN_SERVER_AUTH_H_

#include <grpcpp/server_context.h>

#include <string>

#include "absl/status/statusor.h"
#include "server/job_store.h"

namespace covplan::server {

struct IssuedToken {
  std::string id;
  std::string token;  // shown once; the store keeps only its hash
};
absl::StatusOr<IssuedToken> IssueToken(JobStore* store, const std::string& project,
                                       const std::string& label);

class Authorizer {
 public:
  Authorizer(JobStore* store, bool required) : store_(store), required_(required) {}
  bool required() const { return required_; }
  // OK when the call's token may act on `project`.
  grpc::Status Check(const grpc::ServerContext& ctx, const std::string& project) const;
  // The same for an `authorization` value (null: none was sent) from another transport, the
  // viewer's HTTP requests (server/viewer_http.h); `peer` names the caller in the audit line.
  grpc::Status CheckAuthorization(const std::string* authorization, const std::string& project,
                                  const std::string& peer) const;

 private:
  JobStore* store_;
  bool required_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_AUTH_H_
