#include "core/model/sandboxed_conversion.h"

#include <signal.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;

void WriteAll(int fd, const std::string& bytes) {
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

// The child's status as "<code>\n<message>".
absl::Status ParseStatus(const std::string& text) {
  const size_t nl = text.find('\n');
  int code = 0;
  if (nl == std::string::npos || !absl::SimpleAtoi(text.substr(0, nl), &code) || code <= 0 ||
      code > static_cast<int>(absl::StatusCode::kUnauthenticated)) {
    return absl::OkStatus();
  }
  return absl::Status(static_cast<absl::StatusCode>(code), text.substr(nl + 1));
}

}  // namespace

absl::StatusOr<CachedBundle> LoadOrConvertInChild(const std::string& model_path,
                                                  const v1::ConversionParams& params,
                                                  const std::string& cache_root, Context& ctx,
                                                  const ConversionLimits& limits,
                                                  const ChildLimits& sandbox) {
  auto digest = DigestConversion(model_path, params);
  if (!digest.ok()) return digest.status();
  if (auto cached = LoadCached(digest->key, cache_root, ctx); cached.ok()) return cached;
  const ChildResult r = RunForked(
      [&](int message_fd) {
        // The digest and the cache lookup are this process's already.
        auto converted = ConvertIntoCache(model_path, *digest, params, cache_root, ctx, limits);
        if (converted.ok()) return 0;
        WriteAll(message_fd, absl::StrCat(static_cast<int>(converted.status().code()), "\n",
                                          converted.status().message()));
        return 1;
      },
      sandbox);
  const std::string file = fs::path(model_path).filename().string();
  if (!r.started) return absl::InternalError("cannot start the conversion: fork failed");
  if (r.timed_out) {
    return absl::DeadlineExceededError(absl::StrFormat(
        "converting %s took longer than its limit of %.0f s", file, sandbox.timeout_s));
  }
  if (r.signal == SIGXCPU) {
    return absl::DeadlineExceededError(absl::StrFormat(
        "converting %s used more than its limit of %.0f s of CPU time", file, sandbox.cpu_s));
  }
  if (r.signal != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the importer crashed on %s (signal %d, %s): the file is malformed, or uses what the "
        "importer cannot read",
        file, r.signal, strsignal(r.signal)));
  }
  if (r.exit_code == kForkedOutOfMemoryExit) {
    return absl::ResourceExhaustedError(
        sandbox.memory_bytes > 0
            ? absl::StrFormat("converting %s needed more memory than its limit of %d bytes", file,
                              sandbox.memory_bytes)
            : absl::StrFormat("converting %s ran out of memory", file));
  }
  if (r.signal == SIGKILL) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the conversion of %s was killed (signal 9): past its CPU time hard limit, or by the "
        "system's out-of-memory killer",
        file));
  }
  if (r.exit_code != 0) {
    const absl::Status s = ParseStatus(r.out);
    if (!s.ok()) return s;
    // The child reports every error it returns; an exit without one is a fault handler's (a
    // sanitizer's report of the importer's crash) or a library's exit().
    return absl::InvalidArgumentError(absl::StrFormat(
        "the importer crashed on %s (it ended with exit code %d and no message): the file is "
        "malformed, or uses what the importer cannot read",
        file, r.exit_code));
  }
  auto converted = LoadCached(digest->key, cache_root, ctx);
  if (!converted.ok()) return converted.status();
  converted->cache_hit = false;
  return converted;
}

}  // namespace covplan
