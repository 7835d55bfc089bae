// Runs a program (RunChild) or a function (RunForked) as a child process under ChildLimits,
// its stdout and stderr captured. Models are converted this way: third-party importers crash,
// hang or allocate without end on some files (assimp 5.2.5 on crafted PLY, FBX, COLLADA, GLB
// files), and that must never end the caller.
#ifndef COVPLAN_CORE_UTIL_CHILD_PROCESS_H_
#define COVPLAN_CORE_UTIL_CHILD_PROCESS_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace covplan {

struct ChildResult {
  bool started = false;
  bool timed_out = false;
  bool cancelled = false;  // killed because `cancel` was set
  int exit_code = -1;      // when it exited
  int signal = 0;          // when a signal ended it
  // The largest resident set of the child, or of one of the children it waited for (rusage).
  uint64_t peak_rss_bytes = 0;
  std::string out, err;
};

// The limits a child runs under; 0 leaves one out. The child's own children inherit them.
struct ChildLimits {
  // Wall clock: the child is killed after it (RunChild, RunForked).
  double timeout_s = 0;
  // RLIMIT_DATA: the memory it can write to (heap, private mappings), not address space it
  // only reserves. An allocation past it fails (std::bad_alloc), the process does not hang.
  uint64_t memory_bytes = 0;
  // RLIMIT_AS: all its mappings, reserved ones too. Node.js reserves about 10 GB per
  // WebAssembly memory (web-ifc), so under 16 GB the IFC reader cannot start.
  uint64_t address_space_bytes = 0;
  // RLIMIT_CPU, summed over its threads: SIGXCPU at the limit, SIGKILL 5 s later. Ends a child
  // nobody waits on any more (its parent killed with -9).
  double cpu_s = 0;
  // RLIMIT_STACK: the main thread's stack (in a program RunChild starts, also glibc's default
  // for the threads it makes): a runaway recursion ends in SIGSEGV at it.
  uint64_t stack_bytes = 0;
};

// Applies `limits` to this process (in a child, before exec or the work); AddressSanitizer and
// ThreadSanitizer builds leave memory and address space unlimited (their shadow counts).
void ApplyChildLimits(const ChildLimits& limits);

// argv[0] is the program: a path, or a name looked up in PATH. `scratch_dir` holds the
// captured output files. `cancel` (null: never), set by another thread, kills the child within
// 20 ms. The child dies with the thread that started it.
ChildResult RunChild(const std::vector<std::string>& argv, const std::string& scratch_dir,
                     const ChildLimits& limits, const std::atomic<bool>* cancel = nullptr);
// The same with a timeout and a memory limit only.
ChildResult RunChild(const std::vector<std::string>& argv, const std::string& scratch_dir,
                     double timeout_s, uint64_t memory_limit_bytes = 0,
                     const std::atomic<bool>* cancel = nullptr);

// RunForked's exit code when `body` ran out of memory (std::bad_alloc under memory_bytes).
inline constexpr int kForkedOutOfMemoryExit = 86;

// Runs `body` in a forked copy of this process under `limits`; its return value is the exit
// code. The child shares this process's stdout and stderr (out and err stay empty), and `body`
// may report through `message` (a pipe to the parent): ChildResult.out holds its first 64 KB
// (and up to one read more).
// fork copies only the calling thread, so this must run before the process starts threads of
// its own (a oneTBB pool made before would hang the child).
ChildResult RunForked(const std::function<int(int message_fd)>& body, const ChildLimits& limits);

// "exit code 1: <last stderr line>", "killed by signal 11 (SIGSEGV)", "timed out after N s".
std::string DescribeFailure(const ChildResult& r, double timeout_s);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_CHILD_PROCESS_H_
