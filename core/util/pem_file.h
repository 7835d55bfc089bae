// Reads the PEM files of TLS (certificates, chains, private keys) with OpenSSL's own readers,
// so a wrong file is refused at start with an error that names it and what it was meant to be,
// instead of gRPC's handshake failure much later. `what` names the file for the user (e.g.
// "--tls-cert"). NotFound when the file cannot be read, InvalidArgument when OpenSSL cannot read
// what it should hold. The text is returned as read, for gRPC's credentials.
#ifndef COVPLAN_CORE_UTIL_PEM_FILE_H_
#define COVPLAN_CORE_UTIL_PEM_FILE_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace covplan {

// One or more X.509 certificates (a chain: the leaf first).
absl::StatusOr<std::string> ReadCertificatePem(const std::string& path, const std::string& what);
// One unencrypted private key (PKCS#8 "PRIVATE KEY", or "RSA/EC PRIVATE KEY").
absl::StatusOr<std::string> ReadPrivateKeyPem(const std::string& path, const std::string& what);
// InvalidArgument unless `key_pem` is the private key of the first certificate of `cert_pem`
// (X509_check_private_key).
absl::Status CheckKeyMatchesCertificate(const std::string& cert_pem, const std::string& key_pem,
                                        const std::string& key_what, const std::string& cert_what);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_PEM_FILE_H_
