// Server logs through spdlog on stderr: a human format (coloured on a terminal) or, with
// --log-format json, one JSON object per line with timestamp (UTC, ISO 8601), level, project,
// job and message, for log shippers. Callers name the project and job instead of formatting
// them into the message, so both formats carry them as fields. Never log credentials.
#ifndef COVPLAN_SERVER_LOG_H_
#define COVPLAN_SERVER_LOG_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace covplan::server {

enum class LogFormat { kHuman, kJson };
absl::StatusOr<LogFormat> ParseLogFormat(const std::string& name);

// Sets the process's logger; before it is called, logs go to stderr in the human format.
void InitLogging(LogFormat format);

// Every message is logged as one line of valid UTF-8 of at most kMaxLogMessageBytes (project
// and job: kMaxLogFieldBytes), cut with "…"; in the human format control characters and
// backslashes are escaped ("\n", "\x1B"), in JSON they are JSON escapes.
inline constexpr size_t kMaxLogMessageBytes = 4096, kMaxLogFieldBytes = 256;

enum class LogLevel { kInfo, kWarning, kError };
void Log(LogLevel level, std::string_view message, std::string_view project = {},
         std::string_view job = {});

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_LOG_H_
