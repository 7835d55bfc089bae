// A covplan-server process for integration tests: started on a free loopback port with its own
// data folder, ready once its health check says SERVING; stopped (SIGTERM) when destroyed.
#ifndef COVPLAN_TESTS_SUPPORT_SERVER_PROCESS_H_
#define COVPLAN_TESTS_SUPPORT_SERVER_PROCESS_H_

#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "client/remote/remote_client.h"
#include "tests/support/port_file.h"
#include "tests/support/run_command.h"

namespace covplan {

// One server process; killed (SIGKILL) or stopped (SIGTERM) by the test.
class Server {
 public:
  // `log_path`: where the server's stdout and stderr go (appended); the test's own by default.
  // `max_file_bytes` > 0: no file the server (or its converter) writes may grow past it
  // (RLIMIT_FSIZE, SIGXFSZ ignored, so writes fail with EFBIG): a full disk, without root.
  // `connection`: how the readiness check reaches the server (TLS for a server given --tls-*).
  Server(const std::string& data_dir, std::vector<std::string> extra = {},
         std::string log_path = "", uint64_t max_file_bytes = 0,
         remote::ConnectionOptions connection = {})
      : data_dir_(data_dir),
        log_path_(std::move(log_path)),
        max_file_bytes_(max_file_bytes),
        connection_(std::move(connection)) {
    args_ = {COVPLAN_SERVER_BIN, "--data-dir", data_dir};
    // Tests run without access tokens unless they ask for them with "--require-auth" (not a
    // server flag: it only keeps --insecure-no-auth off).
    bool auth = false;
    for (auto it = extra.begin(); it != extra.end();) {
      if (*it == "--require-auth") {
        auth = true;
        it = extra.erase(it);
      } else {
        ++it;
      }
    }
    if (!auth) args_.push_back("--insecure-no-auth");
    args_.insert(args_.end(), extra.begin(), extra.end());
    Start();
  }
  // Starts the server (again, after Stop) on the same port and data folder; the first start on
  // port 0, the port the system picks (unless `extra` has "--listen", "host:port": a server
  // that cannot write its port file, on a full disk). Returns once it is SERVING.
  void Start() {
    const pid_t test_pid = getpid();
    const std::string port_file = data_dir_ + ".ports";
    std::filesystem::remove(port_file);
    std::vector<std::string> args = args_;
    const bool own_port = std::find(args.begin(), args.end(), "--listen") != args.end();
    if (!own_port) {
      args.insert(args.end(),
                  {"--listen", "127.0.0.1:" + std::to_string(port_), "--port-file", port_file});
    }
    pid_ = fork();
    if (pid_ == 0) {
      // Dies with the test: a test process that aborts (a sanitizer report, a crash) must not
      // leave its server running, holding CTest's output pipe open until the timeout.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != test_pid) _exit(127);
      if (max_file_bytes_ > 0) {
        signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{max_file_bytes_, RLIM_INFINITY};  // the test may lift it again
        setrlimit(RLIMIT_FSIZE, &limit);
      }
      if (!log_path_.empty()) {
        const int fd = open(log_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        dup2(fd, 1);
        dup2(fd, 2);
      }
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    if (own_port) {  // "--listen", "host:port" given by the test
      address_ = *(std::find(args.begin(), args.end(), "--listen") + 1);
    } else {
      const ServedPorts ports = WaitForPortFile(port_file, pid_, std::chrono::seconds(30));
      if (ports.grpc == 0) {
        ADD_FAILURE() << "the server wrote no port file " << port_file;
        return;
      }
      port_ = ports.grpc;
      metrics_port_ = ports.metrics;
      address_ = "127.0.0.1:" + std::to_string(port_);
    }
    remote::RemoteClient client(address_, connection_, 2);
    for (int i = 0; i < 100; ++i) {
      auto serving = client.Serving();
      if (serving.ok() && *serving) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "the server did not come up on " << address_;
  }
  ~Server() { Stop(SIGTERM); }
  void Stop(int signal) {
    if (pid_ <= 0) return;
    kill(pid_, signal);
    int status = 0;
    waitpid(pid_, &status, 0);
    exit_status_ = status;
    pid_ = -1;
  }
  const std::string& address() const { return address_; }
  int metrics_port() const { return metrics_port_; }  // with --metrics-listen 127.0.0.1:0
  pid_t pid() const { return pid_; }
  int exit_status() const { return exit_status_; }

 private:
  std::string data_dir_, address_, log_path_;
  uint64_t max_file_bytes_ = 0;
  remote::ConnectionOptions connection_;
  std::vector<std::string> args_;
  int port_ = 0, metrics_port_ = 0;
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

// `covplan-server token ARGS --data-dir DIR` (the admin command, on the data folder directly):
// its one-line answer on stdout, e.g. the token `create` issued.
inline std::string TokenAdmin(const std::string& data_dir, const std::string& args) {
  return testing_util::RunCommand(std::string(COVPLAN_SERVER_BIN) + " token " + args +
                                  " --data-dir " + data_dir + " 2>/dev/null")
      .line();
}

}  // namespace covplan

#endif  // COVPLAN_TESTS_SUPPORT_SERVER_PROCESS_H_
