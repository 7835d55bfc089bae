// Shell commands from tests: a command line run by /bin/sh, its exit code and its stdout.
#ifndef COVPLAN_TESTS_SUPPORT_RUN_COMMAND_H_
#define COVPLAN_TESTS_SUPPORT_RUN_COMMAND_H_

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace covplan::testing_util {

struct CommandResult {
  int exit_code = -1;  // -1: it did not start, or a signal ended it
  std::string out;     // stdout; append "2>&1" to the command for stderr too
  // `out` without its trailing newlines: a command's one-line answer.
  std::string line() const {
    std::string s = out;
    while (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
};

inline CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace covplan::testing_util

#endif  // COVPLAN_TESTS_SUPPORT_RUN_COMMAND_H_
