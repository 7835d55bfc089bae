#include "core/util/pem_file.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <memory>

#include "core/util/file_io.h"

namespace covplan {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Certificate = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;

Bio MemoryBio(const std::string& text) {
  return Bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

// Never asks for a passphrase (OpenSSL's default callback would prompt on the terminal).
int NoPassphrase(char*, int, int, void*) { return 0; }

// OpenSSL's reason for the last failure, and the error queue cleared.
std::string OpenSslReason() {
  const unsigned long e = ERR_peek_last_error();
  std::string reason = e == 0 ? "" : ERR_reason_error_string(e) ? ERR_reason_error_string(e) : "";
  ERR_clear_error();
  return reason;
}

Certificate FirstCertificate(const std::string& pem) {
  Bio bio = MemoryBio(pem);
  Certificate cert(PEM_read_bio_X509(bio.get(), nullptr, NoPassphrase, nullptr));
  ERR_clear_error();
  return cert;
}

Key PrivateKey(const std::string& pem) {
  Bio bio = MemoryBio(pem);
  return Key(PEM_read_bio_PrivateKey(bio.get(), nullptr, NoPassphrase, nullptr));
}

}  // namespace

absl::StatusOr<std::string> ReadCertificatePem(const std::string& path, const std::string& what) {
  auto text = ReadFile(path);
  if (!text.ok()) return absl::NotFoundError(what + ": cannot read " + path);
  Bio bio = MemoryBio(*text);
  int certificates = 0;
  while (Certificate(PEM_read_bio_X509(bio.get(), nullptr, NoPassphrase, nullptr))) {
    ++certificates;
  }
  const std::string reason = OpenSslReason();  // the end of the file, after the last one
  if (certificates == 0) {
    return absl::InvalidArgumentError(what + ": " + path + " is not a PEM CERTIFICATE file" +
                                      (reason.empty() ? "" : " (OpenSSL: " + reason + ")"));
  }
  return text;
}

absl::StatusOr<std::string> ReadPrivateKeyPem(const std::string& path, const std::string& what) {
  auto text = ReadFile(path);
  if (!text.ok()) return absl::NotFoundError(what + ": cannot read " + path);
  if (!PrivateKey(*text)) {
    const std::string reason = OpenSslReason();
    return absl::InvalidArgumentError(what + ": " + path +
                                      " is not a PEM PRIVATE KEY file without a passphrase" +
                                      (reason.empty() ? "" : " (OpenSSL: " + reason + ")"));
  }
  return text;
}

absl::Status CheckKeyMatchesCertificate(const std::string& cert_pem, const std::string& key_pem,
                                        const std::string& key_what, const std::string& cert_what) {
  Certificate cert = FirstCertificate(cert_pem);
  Key key = PrivateKey(key_pem);
  const bool match = cert && key && X509_check_private_key(cert.get(), key.get()) == 1;
  ERR_clear_error();
  if (!match) {
    return absl::InvalidArgumentError(key_what + " is not the private key of " + cert_what +
                                      "'s certificate");
  }
  return absl::OkStatus();
}

}  // namespace covplan
