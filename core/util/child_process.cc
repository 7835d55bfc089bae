#include "core/util/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>
#include <string_view>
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

// Lowers a limit, never above the hard limit this process inherited (an unprivileged process
// cannot raise it: asking would fail and leave the limit unset).
void SetLimit(int resource, rlim_t soft, rlim_t hard) {
  rlimit now{};
  if (getrlimit(resource, &now) == 0 && now.rlim_max != RLIM_INFINITY) {
    soft = std::min(soft, now.rlim_max);
    hard = std::min(hard, now.rlim_max);
  }
  const rlimit limit{soft, hard};
  setrlimit(resource, &limit);
}

// Waits for `pid` until it ends, `cancel` is set or `timeout_s` (0: none) passed.
void Wait(pid_t pid, double timeout_s, const std::atomic<bool>* cancel, ChildResult& r) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  rusage usage{};
  for (;;) {
    const pid_t done = wait4(pid, &status, WNOHANG, &usage);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      kill(pid, SIGKILL);  // cannot wait on it: do not leave it running
      return;
    }
    if (cancel != nullptr && cancel->load()) {
      kill(pid, SIGKILL);
      wait4(pid, &status, 0, &usage);
      r.cancelled = true;
      break;
    }
    if (timeout_s > 0 && std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      wait4(pid, &status, 0, &usage);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.peak_rss_bytes = static_cast<uint64_t>(usage.ru_maxrss) * 1024;  // ru_maxrss is in KiB
}

}  // namespace

void ApplyChildLimits(const ChildLimits& limits) {
  if (!kSanitizedBuild && limits.memory_bytes > 0) {
    SetLimit(RLIMIT_DATA, limits.memory_bytes, limits.memory_bytes);
  }
  if (!kSanitizedBuild && limits.address_space_bytes > 0) {
    SetLimit(RLIMIT_AS, limits.address_space_bytes, limits.address_space_bytes);
  }
  if (limits.cpu_s > 0) {
    const rlim_t cpu = static_cast<rlim_t>(std::ceil(limits.cpu_s));
    SetLimit(RLIMIT_CPU, cpu, cpu + 5);
  }
  if (limits.stack_bytes > 0) SetLimit(RLIMIT_STACK, limits.stack_bytes, limits.stack_bytes);
}

ChildResult RunChild(const std::vector<std::string>& argv, const std::string& scratch_dir,
                     double timeout_s, uint64_t memory_limit_bytes,
                     const std::atomic<bool>* cancel) {
  ChildLimits limits;
  limits.timeout_s = timeout_s;
  limits.memory_bytes = memory_limit_bytes;
  return RunChild(argv, scratch_dir, limits, cancel);
}

ChildResult RunChild(const std::vector<std::string>& argv, const std::string& scratch_dir,
                     const ChildLimits& limits, const std::atomic<bool>* cancel) {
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
    ApplyChildLimits(limits);
    execvp(args[0], args.data());
    _exit(127);
  }
  r.started = true;
  Wait(pid, limits.timeout_s, cancel, r);
  r.out = Slurp(out_path);
  r.err = Slurp(err_path);
  return r;
}

ChildResult RunForked(const std::function<int(int message_fd)>& body, const ChildLimits& limits) {
  ChildResult r;
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) return r;
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    return r;
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    close(pipe_fds[0]);
    ApplyChildLimits(limits);
    int code = 1;
    try {
      code = body(pipe_fds[1]);
    } catch (const std::bad_alloc&) {
      code = kForkedOutOfMemoryExit;
    }
    std::fflush(stdout);
    std::fflush(stderr);
    _exit(code);
  }
  close(pipe_fds[1]);
  r.started = true;
  // The message is read as it comes: a child blocked on a full pipe would never end.
  std::thread reader([&] {
    char buf[4096];
    for (ssize_t n; (n = read(pipe_fds[0], buf, sizeof buf)) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      if (r.out.size() < (64u << 10)) r.out.append(buf, static_cast<size_t>(n));
    }
  });
  Wait(pid, limits.timeout_s, nullptr, r);
  reader.join();
  close(pipe_fds[0]);
  return r;
}

std::string DescribeFailure(const ChildResult& r, double timeout_s) {
  if (!r.started) return "could not start the converter";
  if (r.timed_out) return absl::StrFormat("conversion timed out after %.0f s", timeout_s);
  if (r.signal != 0) {
    return absl::StrFormat(
        "the importer crashed on the file (signal %d, %s): it is malformed, or uses what the "
        "importer cannot read",
        r.signal, strsignal(r.signal));
  }
  // The converter's error: from its last "<program>: error: " to the end (a message may hold
  // newlines of its own, from the request), else its last non-empty line.
  size_t at = std::string::npos, length = 0;
  for (const std::string_view prefix : {"covplan-convert: error: ", "covplan: error: "}) {
    const size_t found = r.err.rfind(prefix);
    if (found != std::string::npos && (at == std::string::npos || found > at)) {
      at = found;
      length = prefix.size();
    }
  }
  if (at != std::string::npos) {
    std::string message = r.err.substr(at + length);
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
