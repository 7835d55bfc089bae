// SHA-256 of bytes and files (OpenSSL EVP), as lower-case hex. Used for the bundle key and
// for the per-file checksums that detect a corrupt bundle.
#ifndef COVPLAN_CORE_UTIL_SHA256_H_
#define COVPLAN_CORE_UTIL_SHA256_H_

#include <memory>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace covplan {

// Incremental hasher: Update() any number of times, then HexDigest() once.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void Update(std::string_view bytes);
  std::string HexDigest();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string Sha256Hex(std::string_view bytes);
absl::StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_SHA256_H_
