#include "server/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <nlohmann/json.hpp>

#include "core/util/utf8.h"

namespace covplan::server {
namespace {

std::atomic<LogFormat> g_format{LogFormat::kHuman};

std::shared_ptr<spdlog::logger> Logger() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::stderr_color_mt("covplan");
    l->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] %v");
    return l;
  }();
  return logger;
}

}  // namespace

absl::StatusOr<LogFormat> ParseLogFormat(const std::string& name) {
  if (name == "human" || name == "text") return LogFormat::kHuman;
  if (name == "json") return LogFormat::kJson;
  return absl::InvalidArgumentError("--log-format is human or json, not " + name);
}

void InitLogging(LogFormat format) {
  g_format = format;
  auto logger = Logger();
  if (format == LogFormat::kJson) {
    // The message part (%v) is the rest of the object, already JSON.
    logger->set_pattern(R"({"timestamp":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})",
                        spdlog::pattern_time_type::utc);
  }
  logger->flush_on(spdlog::level::info);
}

void Log(LogLevel level, std::string_view message, std::string_view project, std::string_view job) {
  const auto spd = level == LogLevel::kInfo      ? spdlog::level::info
                   : level == LogLevel::kWarning ? spdlog::level::warn
                                                 : spdlog::level::err;
  // One line per call, whatever the values hold: valid UTF-8, cut to a length, and (human
  // format) control characters escaped so a robot name cannot forge a line.
  std::string line;
  if (g_format == LogFormat::kJson) {
    const nlohmann::ordered_json fields = {{"project", ToValidUtf8(project, kMaxLogFieldBytes)},
                                           {"job", ToValidUtf8(job, kMaxLogFieldBytes)},
                                           {"message", ToValidUtf8(message, kMaxLogMessageBytes)}};
    line = fields.dump();
    line = line.substr(1, line.size() - 2);  // the pattern's object holds these members too
  } else {
    if (!job.empty()) {
      line = EscapeForLog(job, kMaxLogFieldBytes) + ": ";
    } else if (!project.empty()) {
      line = "projects/" + EscapeForLog(project, kMaxLogFieldBytes) + ": ";
    }
    line += EscapeForLog(message, kMaxLogMessageBytes);
  }
  Logger()->log(spd, "{}", line);
}

}  // namespace covplan::server
