// Runs a program as a child process with a time limit, its stdout and stderr captured. The
// service converts models this way: third-party importers crash or hang on some files (assimp
// 5.2.5 segfaults on IFC4 tessellated geometry, loops on a truncated PLY header), and that
// must never take the server down.
#ifndef COVPLAN_CORE_UTIL_CHILD_PROCESS_H_
#define COVPLAN_CORE_UTIL_CHILD_PROCESS_H_

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace covplan {

struct ChildResult {
  bool started = false;
  bool timed_out = false;
  bool cancelled = false;  // killed because `cancel` was set
  int exit_code = -1;      // when it exited
  int signal = 0;          // when a signal ended it
  std::string out, err;
};

// argv[0] is the program: a path, or a name looked up in PATH. `scratch_dir` holds the
// captured output files.
// `memory_limit_bytes` (0: none) caps the memory the child can write to (RLIMIT_DATA: heap and
// private mappings, not reserved address space): an 8 KB COLLADA file found by the fuzzer made
// assimp allocate 19 GB; under the limit it fails cleanly.
// `cancel` (null: never), set by another thread, kills the child within 20 ms.
ChildResult RunChild(const std::vector<std::string>& argv, const std::string& scratch_dir,
                     double timeout_s, uint64_t memory_limit_bytes = 0,
                     const std::atomic<bool>* cancel = nullptr);

// "exit code 1: <last stderr line>", "killed by signal 11 (SIGSEGV)", "timed out after N s".
std::string DescribeFailure(const ChildResult& r, double timeout_s);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_CHILD_PROCESS_H_
