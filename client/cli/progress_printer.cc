#include "client/cli/progress_printer.h"

#include <unistd.h>

#include <cstdio>

namespace covplan::cli {

ProgressPrinter::ProgressPrinter(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0) {}

Context ProgressPrinter::MakeContext() {
  return Context([this](LogLevel l, std::string_view m) { OnLog(l, m); },
                 [this](std::string_view s, double f) { OnProgress(s, f); });
}

void ProgressPrinter::OnProgress(std::string_view stage, double fraction) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    stage_ = std::string(stage);
    stage_start_ = now;
    last_percent_ = -1;
  }
  if (fraction >= 1.0) {
    const double s = std::chrono::duration<double>(now - stage_start_).count();
    std::fprintf(stderr, "%s  %-16s done  %8.2f s\n", tty_ ? "\r\033[K" : "", stage_.c_str(), s);
    stage_.clear();
    return;
  }
  const int percent = static_cast<int>(fraction * 100);
  if (tty_ && percent != last_percent_) {
    std::fprintf(stderr, "\r\033[K  %-16s %3d %%", stage_.c_str(), percent);
    std::fflush(stderr);
  }
  last_percent_ = percent;
}

void ProgressPrinter::OnLog(LogLevel level, std::string_view message) {
  if (quiet_ && level == LogLevel::kInfo) return;
  const char* tag = level == LogLevel::kError     ? "error"
                    : level == LogLevel::kWarning ? "warning"
                                                  : "info";
  std::fprintf(stderr, "%scovplan: %s: %.*s\n", tty_ ? "\r\033[K" : "", tag,
               static_cast<int>(message.size()), message.data());
}

}  // namespace covplan::cli
