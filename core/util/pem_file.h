// Reads a PEM file (certificate, chain or private key) for TLS, with an error that names the
// file and what it was meant to be, instead of gRPC's handshake failure much later.
#ifndef COVPLAN_CORE_UTIL_PEM_FILE_H_
#define COVPLAN_CORE_UTIL_PEM_FILE_H_

#include <string>

#include "absl/status/statusor.h"

namespace covplan {

// `what`: e.g. "--tls-cert"; `label`: the PEM block expected ("CERTIFICATE", or "PRIVATE KEY"
// which also matches "RSA PRIVATE KEY" and "EC PRIVATE KEY"). NotFound when unreadable,
// InvalidArgument when it holds no such block.
absl::StatusOr<std::string> ReadPemFile(const std::string& path, const std::string& what,
                                        const std::string& label);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_PEM_FILE_H_
