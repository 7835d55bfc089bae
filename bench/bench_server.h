// A covplan-server process for the benchmarks: started on a free loopback port (loopback
// only: a benchmark never loads anything but this machine) with a fresh data folder under the
// temp directory, ready once its health check says SERVING; SIGTERM and the folder removed
// when destroyed. `extra`: more server flags. The server's output goes to <temp>/<name>.log.
#ifndef COVPLAN_BENCH_BENCH_SERVER_H_
#define COVPLAN_BENCH_BENCH_SERVER_H_

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "client/remote/remote_client.h"
#include "tests/support/port_file.h"

namespace covplan {

class BenchServer {
 public:
  // `shared_data`: a data folder other servers use too (replicas), kept when this one ends.
  BenchServer(const std::string& name, std::vector<std::string> extra = {},
              const std::string& shared_data = "")
      : data_(shared_data.empty() ? (std::filesystem::temp_directory_path() / name).string()
                                  : shared_data),
        log_((std::filesystem::temp_directory_path() / name).string() + ".log"),
        own_data_(shared_data.empty()) {
    if (own_data_) std::filesystem::remove_all(data_);
    const std::string port_file =
        (std::filesystem::temp_directory_path() / name).string() + ".ports";
    std::filesystem::remove(port_file);
    std::vector<std::string> args = {
        COVPLAN_SERVER_BIN, "--listen",   "127.0.0.1:0", "--port-file",
        port_file,          "--data-dir", data_,         "--insecure-no-auth"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    const ServedPorts ports = WaitForPortFile(port_file, pid_, std::chrono::seconds(30));
    if (ports.grpc == 0) return;  // ready() stays false
    address_ = "127.0.0.1:" + std::to_string(ports.grpc);
    remote::RemoteClient client(address_, 2);
    for (int i = 0; i < 100 && !ready_; ++i) {
      auto s = client.Serving();
      ready_ = s.ok() && *s;
      if (!ready_) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  ~BenchServer() { Stop(SIGTERM); }
  void Stop(int signal) {
    if (pid_ <= 0) return;
    kill(pid_, signal);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    if (own_data_) std::filesystem::remove_all(data_);
  }
  bool ready() const { return ready_; }
  const std::string& address() const { return address_; }
  const std::string& data_dir() const { return data_; }
  const std::string& log_path() const { return log_; }
  pid_t pid() const { return pid_; }

 private:
  std::string data_, log_, address_;
  bool own_data_ = true;
  pid_t pid_ = -1;
  bool ready_ = false;
};

}  // namespace covplan

#endif  // COVPLAN_BENCH_BENCH_SERVER_H_
