// API errors with details (AIP-193). Every error a service answers carries a google.rpc.Status
// in gRPC's status details (the `grpc-status-details-bin` trailer): the code and message of the
// grpc::Status, an ErrorInfo {reason, domain "covplan.dev", metadata} and, when fields of the
// request are at fault, a BadRequest naming them. Reasons are UPPER_SNAKE_CASE and stable: a
// client branches on the reason, never on the message (docs/api.md lists them).
//
// Code below the services attaches the details to an absl::Status as payloads (type URL ->
// serialised message), so they pass through code that knows nothing of gRPC; ToGrpc puts them
// on the wire and gives an error that has no reason one named after its code ("NOT_FOUND").
//
// Messages show no server path: ToGrpc replaces the folders given to SetServerPaths and any
// other absolute path by "<server path>".
//
// Thread safety: SetServerPaths once before serving; the rest are functions of their arguments.
#ifndef COVPLAN_SERVER_API_ERROR_H_
#define COVPLAN_SERVER_API_ERROR_H_

#include <grpcpp/support/status.h>

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"

namespace covplan::server {

inline constexpr char kErrorDomain[] = "covplan.dev";

// `s` with an ErrorInfo of this reason and metadata (replacing one it had). OK stays OK.
absl::Status WithReason(absl::Status s, std::string_view reason,
                        const std::map<std::string, std::string>& metadata = {});

// INVALID_ARGUMENT with `message`, a BadRequest naming `field` (a request field's path, like
// "header.sha256") and an ErrorInfo of `reason`.
absl::Status FieldError(std::string_view field, std::string_view message,
                        std::string_view reason = "INVALID_ARGUMENT");

// `s` with a BadRequest naming `field` (replacing one it had). OK stays OK.
absl::Status WithField(absl::Status s, std::string_view field);

// ALREADY_EXISTS (REQUEST_ID_REUSED, a BadRequest on `field`, metadata request_id and `kind`:
// `made`): `request_id` made `made` (a "job", a "model") for a request that `differs`.
absl::Status RequestIdReused(std::string_view field, const std::string& request_id,
                             const std::string& kind, const std::string& made,
                             const std::string& differs);

// The reason of the ErrorInfo attached to `s` ("" when none).
std::string ErrorReason(const absl::Status& s);

// The wire form: code, message (valid UTF-8, at most 1 KiB, server paths replaced) and the
// details; a reason from the code when `s` has none.
grpc::Status ToGrpc(const absl::Status& s);

// An error made where the status is answered: ToGrpc of a `code` status with `reason`, and a
// BadRequest naming `field` when it is not empty.
grpc::Status ApiError(grpc::StatusCode code, std::string_view message, std::string_view reason,
                      std::string_view field = {});

// The server's own folders (data dir, run-time files), replaced by "<data dir>" etc. in
// messages. Call once before serving.
void SetServerPaths(const std::vector<std::pair<std::string, std::string>>& path_and_name);

// `message` with the server's folders and every other absolute path ("/a/b...") replaced.
std::string RedactPaths(std::string message);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_API_ERROR_H_
