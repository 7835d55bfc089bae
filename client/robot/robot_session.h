// RobotSession: the robot side of ExecutionService.Execute. Send() streams one update and
// returns the server's answers to it (each answer ends with a PROGRESS acknowledging its
// sequence number). A broken stream (Wi-Fi drop, server restart of the connection) is
// reopened with backoff and the session resumed with its id; the unacknowledged update is sent
// again, and the server applies it at most once. Keepalive pings every 20 s.
#ifndef COVPLAN_CLIENT_ROBOT_ROBOT_SESSION_H_
#define COVPLAN_CLIENT_ROBOT_ROBOT_SESSION_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/remote/connection.h"
#include "covplan/v1/service.pb.h"

namespace covplan::robot {

class RobotSession {
 public:
  // `token`: the project's access token; empty: $COVPLAN_TOKEN, if set.
  RobotSession(const std::string& server, const std::string& job, int max_retries = 8,
               const std::string& token = "");
  // The token and TLS as in client/remote/connection.h. Options that cannot be used (an
  // unreadable TLS file) make every Send return that error.
  RobotSession(const std::string& server, const std::string& job,
               const remote::ConnectionOptions& options, int max_retries = 8);
  ~RobotSession();

  // Sets the sequence number and session id; returns the events answering this update.
  absl::StatusOr<std::vector<v1::ExecutionEvent>> Send(v1::RobotUpdate update);
  // The last update again, with its sequence number, on a new connection: what a robot does
  // when the answer was lost on the way. The server answers it as it did the first time.
  absl::StatusOr<std::vector<v1::ExecutionEvent>> Resend();
  const std::string& session_id() const { return session_id_; }
  // Drops the connection, as a Wi-Fi loss would; the next Send reconnects.
  void Disconnect();

 private:
  absl::Status Connect();
  absl::StatusOr<std::vector<v1::ExecutionEvent>> Exchange(v1::RobotUpdate update);
  void NewChannel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string server_, job_, session_id_, authorization_;
  remote::ConnectionOptions options_;
  absl::Status init_;
  uint64_t sequence_ = 0;
  v1::RobotUpdate last_;
  int max_retries_;
};

}  // namespace covplan::robot

#endif  // COVPLAN_CLIENT_ROBOT_ROBOT_SESSION_H_
