// Prints a Context's progress and log lines to stderr: one line per finished stage with its
// seconds; on a terminal, a live percentage of the running stage (with its items done of total
// where the stage counts them) and, after its first 2 s, the seconds left at its pace so far; to
// a file, a line per quarter of a stage running past 5 s.
#ifndef COVPLAN_CLIENT_CLI_PROGRESS_PRINTER_H_
#define COVPLAN_CLIENT_CLI_PROGRESS_PRINTER_H_

#include <chrono>
#include <string>

#include "core/util/context.h"

namespace covplan::cli {

class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet);
  Context MakeContext();

 private:
  void OnProgress(const ProgressReport& report);
  void OnLog(LogLevel level, std::string_view message);

  bool quiet_;
  bool tty_;
  std::string stage_;
  int last_percent_ = -1;
  int last_quarter_ = 0;
  std::chrono::steady_clock::time_point stage_start_;
};

}  // namespace covplan::cli

#endif  // COVPLAN_CLIENT_CLI_PROGRESS_PRINTER_H_
