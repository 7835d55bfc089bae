// The details of the service's errors on the client side (the server's side: server/api_error.h).
// FromGrpc keeps the google.rpc.Status details a server sent (ErrorInfo, BadRequest, ...) as
// payloads of the absl::Status, keyed by their type URL; the readers below take them out again,
// so a caller branches on the error's reason, not on its message.
//
// Thread safety: functions of their arguments.
#ifndef COVPLAN_CLIENT_REMOTE_ERROR_DETAILS_H_
#define COVPLAN_CLIENT_REMOTE_ERROR_DETAILS_H_

#include <grpcpp/support/status.h>

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace covplan::remote {

absl::Status FromGrpc(const grpc::Status& s);

// The ErrorInfo's reason ("MALFORMED_NAME"), domain and metadata; empty when none was sent.
std::string ErrorReason(const absl::Status& s);
std::string ErrorDomain(const absl::Status& s);
std::map<std::string, std::string> ErrorMetadata(const absl::Status& s);

// The request fields a BadRequest names ("header.sha256"), in its order.
std::vector<std::string> ErrorFields(const absl::Status& s);

}  // namespace covplan::remote

#endif  // COVPLAN_CLIENT_REMOTE_ERROR_DETAILS_H_
