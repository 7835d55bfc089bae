// A TCP forwarder on a loopback port, for tests: what a Kubernetes Service does to a robot's
// connection. Each accepted connection is joined to the current target (host:port) and its bytes
// pumped both ways until either side closes; set_target() sends new connections elsewhere, and
// CutAll() closes the open ones (the replica behind them is gone, or the Wi-Fi dropped).
//
// Thread safety: set_target and CutAll may be called from any thread.
#ifndef COVPLAN_TESTS_SUPPORT_TCP_FORWARDER_H_
#define COVPLAN_TESTS_SUPPORT_TCP_FORWARDER_H_

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace covplan::testing_util {

class TcpForwarder {
 public:
  explicit TcpForwarder(std::string target) : target_(std::move(target)) {
    listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(addr);
    const int one = 1;
    setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
        getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len) == 0 &&
        listen(listen_fd_, 64) == 0) {
      port_ = ntohs(addr.sin_port);
    }
    acceptor_ = std::thread([this] { Accept(); });
  }
  ~TcpForwarder() {
    stopping_ = true;
    shutdown(listen_fd_, SHUT_RDWR);
    close(listen_fd_);
    acceptor_.join();
    CutAll();
    std::vector<std::thread> pumps;
    {
      std::lock_guard<std::mutex> lock(mu_);
      pumps.swap(pumps_);
    }
    for (auto& t : pumps) t.join();
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  void set_target(std::string target) {
    std::lock_guard<std::mutex> lock(mu_);
    target_ = std::move(target);
  }
  void CutAll() {
    std::lock_guard<std::mutex> lock(mu_);
    for (int fd : open_) shutdown(fd, SHUT_RDWR);  // their pumps see it and close them
  }

 private:
  static int Connect(const std::string& target) {
    const auto colon = target.rfind(':');
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(std::stoi(target.substr(colon + 1))));
    inet_pton(AF_INET, target.substr(0, colon).c_str(), &addr.sin_addr);
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      close(fd);
      return -1;
    }
    return fd;
  }
  void Accept() {
    while (!stopping_) {
      const int client = accept(listen_fd_, nullptr, nullptr);
      if (client < 0) continue;
      std::string target;
      {
        std::lock_guard<std::mutex> lock(mu_);
        target = target_;
      }
      const int server = Connect(target);
      if (server < 0) {
        close(client);
        continue;
      }
      std::lock_guard<std::mutex> lock(mu_);
      open_.insert(client);
      open_.insert(server);
      pumps_.emplace_back([this, client, server] { Pump(client, server); });
    }
  }
  void Pump(int a, int b) {
    char buf[1 << 16];
    pollfd fds[2] = {{a, POLLIN, 0}, {b, POLLIN, 0}};
    for (bool open = true; open && !stopping_;) {
      if (poll(fds, 2, 200) < 0) break;
      for (int i = 0; i < 2 && open; ++i) {
        if (fds[i].revents == 0) continue;
        const ssize_t n = read(fds[i].fd, buf, sizeof(buf));
        if (n <= 0) {
          open = false;
          break;
        }
        for (ssize_t sent = 0; sent < n;) {
          const ssize_t w = send(fds[1 - i].fd, buf + sent, n - sent, MSG_NOSIGNAL);
          if (w <= 0) {
            open = false;
            break;
          }
          sent += w;
        }
      }
    }
    std::lock_guard<std::mutex> lock(mu_);
    open_.erase(a);
    open_.erase(b);
    close(a);
    close(b);
  }

  int listen_fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::mutex mu_;
  std::string target_;
  std::set<int> open_;
  std::vector<std::thread> pumps_;
  std::thread acceptor_;
};

}  // namespace covplan::testing_util

#endif  // COVPLAN_TESTS_SUPPORT_TCP_FORWARDER_H_
