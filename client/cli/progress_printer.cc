#include "client/cli/progress_printer.h"

#include <unistd.h>

#include <cstdio>

namespace covplan::cli {

ProgressPrinter::ProgressPrinter(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) != 0) {}

Context ProgressPrinter::MakeContext() {
  return Context([this](LogLevel l, std::string_view m) { OnLog(l, m); },
                 [this](const ProgressReport& r) { OnProgress(r); });
}

void ProgressPrinter::OnProgress(const ProgressReport& report) {
  if (quiet_) return;
  const std::string_view stage = report.stage;
  const double fraction = report.fraction;
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    stage_ = std::string(stage);
    stage_start_ = now;
    last_percent_ = -1;
    last_quarter_ = 0;
  }
  if (fraction >= 1.0) {
    const double s = std::chrono::duration<double>(now - stage_start_).count();
    std::fprintf(stderr, "%s  %-16s done  %8.2f s\n", tty_ ? "\r\033[K" : "", stage_.c_str(), s);
    stage_.clear();
    return;
  }
  const int percent = static_cast<int>(fraction * 100);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  // The time left, once the stage has run long enough to tell: its pace so far.
  const double elapsed_s = std::chrono::duration<double>(now - stage_start_).count();
  char detail[128] = "";
  int at = 0;
  if (report.items_total > 0) {
    at = std::snprintf(detail, sizeof detail, "  %llu of %llu %.*s",
                       static_cast<unsigned long long>(report.items_done),
                       static_cast<unsigned long long>(report.items_total),
                       static_cast<int>(report.items_unit.size()), report.items_unit.data());
  }
  if (elapsed_s >= 2.0 && fraction >= 0.02 && at >= 0 && at < static_cast<int>(sizeof detail)) {
    std::snprintf(detail + at, sizeof detail - at, "  %.0f s, about %.0f s left", elapsed_s,
                  elapsed_s * (1.0 - fraction) / fraction);
  }
  if (tty_) {
    std::fprintf(stderr, "\r\033[K  %-16s %3d %%%s", stage_.c_str(), percent, detail);
    std::fflush(stderr);
  } else if (elapsed_s >= 5.0 && percent / 25 > last_quarter_) {
    // A log file gets a line per quarter of a long stage (from its fifth second on).
    std::fprintf(stderr, "  %-16s %3d %%%s\n", stage_.c_str(), percent, detail);
    last_quarter_ = percent / 25;
  }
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
