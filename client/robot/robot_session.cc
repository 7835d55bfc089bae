#include "client/robot/robot_session.h"

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <thread>

#include "client/remote/error_details.h"
#include "covplan/v1/service.grpc.pb.h"

namespace covplan::robot {

struct RobotSession::Impl {
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::ExecutionService::Stub> stub;
  std::unique_ptr<grpc::ClientContext> ctx;
  std::unique_ptr<grpc::ClientReaderWriter<v1::RobotUpdate, v1::ExecutionEvent>> stream;
  void Close() {
    if (stream) {
      ctx->TryCancel();
      stream->Finish();
    }
    stream.reset();
    ctx.reset();
  }
};

RobotSession::RobotSession(const std::string& server, const std::string& job, int max_retries,
                           const std::string& token)
    : RobotSession(server, job, remote::WithToken(token), max_retries) {}

RobotSession::RobotSession(const std::string& server, const std::string& job,
                           const remote::ConnectionOptions& options, int max_retries)
    : impl_(std::make_unique<Impl>()), job_(job), max_retries_(max_retries) {
  const remote::ConnectionOptions resolved = remote::WithEnvironment(options);
  if (!resolved.token.empty()) authorization_ = "Bearer " + resolved.token;
  server_ = server;
  options_ = resolved;
  NewChannel();
}

void RobotSession::NewChannel() {
  impl_->channel = remote::MakeChannel(server_, options_, &init_);  // not OK: Send says so
  impl_->stub = v1::ExecutionService::NewStub(impl_->channel);
}

RobotSession::~RobotSession() { impl_->Close(); }

void RobotSession::Disconnect() { impl_->Close(); }

absl::Status RobotSession::Connect() {
  impl_->Close();
  impl_->ctx = std::make_unique<grpc::ClientContext>();
  if (!authorization_.empty()) impl_->ctx->AddMetadata("authorization", authorization_);
  impl_->stream = impl_->stub->Execute(impl_->ctx.get());
  return impl_->stream ? absl::OkStatus() : absl::UnavailableError("cannot open the stream");
}

absl::StatusOr<std::vector<v1::ExecutionEvent>> RobotSession::Send(v1::RobotUpdate update) {
  if (!init_.ok()) return init_;
  update.set_sequence(++sequence_);
  update.set_job(job_);
  last_ = update;
  return Exchange(std::move(update));
}

absl::StatusOr<std::vector<v1::ExecutionEvent>> RobotSession::Resend() {
  if (!init_.ok()) return init_;
  if (sequence_ == 0) return absl::FailedPreconditionError("no update was sent yet");
  Disconnect();
  return Exchange(last_);
}

absl::StatusOr<std::vector<v1::ExecutionEvent>> RobotSession::Exchange(v1::RobotUpdate update) {
  int delay_ms = 100;
  for (int attempt = 0;; ++attempt) {
    if (!impl_->stream) {
      if (auto s = Connect(); !s.ok()) return s;
    }
    update.set_session_id(session_id_);
    std::vector<v1::ExecutionEvent> events;
    bool acknowledged = false;
    if (impl_->stream->Write(update)) {
      v1::ExecutionEvent e;
      while (impl_->stream->Read(&e)) {
        if (e.kind() == v1::ExecutionEvent::SESSION) session_id_ = e.session_id();
        events.push_back(e);
        if (e.kind() == v1::ExecutionEvent::PROGRESS && e.ack_sequence() == update.sequence()) {
          acknowledged = true;
          break;
        }
      }
    }
    if (acknowledged) return events;
    // The stream broke: see whether the server refused us for good, else reconnect.
    grpc::Status status = impl_->stream->Finish();
    impl_->stream.reset();
    impl_->ctx.reset();
    const auto code = status.error_code();
    if (code == grpc::StatusCode::NOT_FOUND || code == grpc::StatusCode::FAILED_PRECONDITION ||
        code == grpc::StatusCode::INVALID_ARGUMENT || code == grpc::StatusCode::UNAUTHENTICATED ||
        code == grpc::StatusCode::PERMISSION_DENIED) {
      return remote::FromGrpc(status);
    }
    if (attempt >= max_retries_) {
      // A server at its session limit said so; anything else is a lost server.
      if (code == grpc::StatusCode::RESOURCE_EXHAUSTED) {
        return absl::ResourceExhaustedError(status.error_message());
      }
      return absl::UnavailableError("lost the server: " + status.error_message());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    delay_ms = std::min(delay_ms * 2, 5000);
    // A new channel for the new stream: the old one may sit out gRPC's reconnect backoff, and a
    // TLS channel of Debian's gRPC 1.51 whose server went away keeps failing its handshakes
    // (grpc/grpc#33593).
    NewChannel();
  }
}

}  // namespace covplan::robot
