#include "core/util/pem_file.h"

#include "core/util/file_io.h"

namespace covplan {

absl::StatusOr<std::string> ReadPemFile(const std::string& path, const std::string& what,
                                        const std::string& label) {
  auto bytes = ReadFile(path);
  if (!bytes.ok()) return absl::NotFoundError(what + ": cannot read " + path);
  // RFC 7468 section 2: "-----BEGIN <label>-----"; keys may name their algorithm before the
  // label ("EC PRIVATE KEY"), and a file may hold several blocks.
  for (size_t begin = bytes->find("-----BEGIN "); begin != std::string::npos;
       begin = bytes->find("-----BEGIN ", begin + 1)) {
    const size_t line_end = bytes->find('\n', begin);
    const std::string line = bytes->substr(begin, line_end - begin);
    if (line.find(label + "-----") != std::string::npos) return *std::move(bytes);
  }
  return absl::InvalidArgumentError(what + ": " + path + " is not a PEM " + label + " file");
}

}  // namespace covplan
