// The ports a covplan-server started with --port-file serves on (server/server_config.h): the
// tests and benchmarks start it on port 0, so the system picks free ports and no two servers
// race for one.
#ifndef COVPLAN_TESTS_SUPPORT_PORT_FILE_H_
#define COVPLAN_TESTS_SUPPORT_PORT_FILE_H_

#include <sys/types.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

namespace covplan {

struct ServedPorts {
  int grpc = 0;
  int metrics = 0;  // 0: no metrics endpoint
};

// Waits until `pid` has written `path` (the server writes it atomically once it serves), or it
// exits, or `timeout` passes: the ports then, grpc 0 when there are none.
inline ServedPorts WaitForPortFile(const std::string& path, pid_t pid,
                                   std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  ServedPorts ports;
  while (std::chrono::steady_clock::now() < until) {
    std::ifstream in(path);
    std::string name;
    int port = 0;
    while (in >> name >> port) (name == "grpc" ? ports.grpc : ports.metrics) = port;
    if (ports.grpc > 0) return ports;
    siginfo_t exited{};  // WNOWAIT: the caller still reaps it and reads its status
    if (waitid(P_PID, pid, &exited, WEXITED | WNOHANG | WNOWAIT) == 0 && exited.si_pid == pid) {
      return ports;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return ports;
}

}  // namespace covplan

#endif  // COVPLAN_TESTS_SUPPORT_PORT_FILE_H_
