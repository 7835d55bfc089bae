#include "core/util/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/str_format.h"

namespace covplan {
namespace {

#ifdef COVPLAN_SANITIZED  // set by CMake with COVPLAN_SANITIZE or COVPLAN_BUILD_FUZZERS
constexpr bool kSanitizedBuild = true;
#else
constexpr bool kSanitizedBuild = false;
#endif

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

ChildResult RunChild(const std::vector<std::string>& argv, const std::string& scratch_dir,
                     double timeout_s, uint64_t memory_limit_bytes,
                     const std::atomic<bool>* cancel) {
  ChildResult r;
  const std::string out_path = scratch_dir + "/stdout.txt", err_path = scratch_dir + "/stderr.txt";
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) return r;
  if (pid == 0) {
    // Dies with the thread that started it: a server killed with -9 leaves no converter
    // running beside the one its restart queues.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = open("/dev/null", O_RDONLY);
    if (out < 0 || err < 0 || null < 0) _exit(127);
    dup2(null, STDIN_FILENO);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    // RLIMIT_DATA counts the memory a process can write to (heap, private mappings), not
    // address space it only reserves: Node.js reserves 10 GB of guard pages per WebAssembly
    // memory (web-ifc), which an address-space limit refuses. Not under AddressSanitizer/
    // ThreadSanitizer, whose shadow memory would count too.
    if (memory_limit_bytes > 0 && !kSanitizedBuild) {
      const rlimit limit{memory_limit_bytes, memory_limit_bytes};
      setrlimit(RLIMIT_DATA, &limit);
    }
    execvp(args[0], args.data());
    _exit(127);
  }
  r.started = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (cancel != nullptr && cancel->load()) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      r.cancelled = true;
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.out = Slurp(out_path);
  r.err = Slurp(err_path);
  return r;
}

std::string DescribeFailure(const ChildResult& r, double timeout_s) {
  if (!r.started) return "could not start the converter";
  if (r.timed_out) return absl::StrFormat("conversion timed out after %.0f s", timeout_s);
  if (r.signal != 0) {
    return absl::StrFormat("the importer crashed (signal %d, %s)", r.signal, strsignal(r.signal));
  }
  // The converter's error: from its last "covplan: error: " to the end (a message may hold
  // newlines of its own, from the request), else its last non-empty line.
  const std::string prefix = "covplan: error: ";
  if (const size_t at = r.err.rfind(prefix); at != std::string::npos) {
    std::string message = r.err.substr(at + prefix.size());
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r')) {
      message.pop_back();
    }
    if (!message.empty()) return message;
  }
  std::string last;
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) last = line;
  }
  return last.empty() ? absl::StrFormat("the converter exited with code %d", r.exit_code) : last;
}

}  // namespace covplan
