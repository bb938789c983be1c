// How every networked subcommand reaches the server: the shared flags, the
// channel, the per-call context (deadline and token) and the one-line
// messages for calls that fail.
//
//   ConnectionFlags flags;
//   flags.Register(*command);          // --server --ca --cert --key --token --timeout --map --json
//   ...
//   Result<Connection> server = Connection::Open(flags);
//   if (!server.ok()) return ReportOpenFailure(server.status());
//   auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
//   grpc::ClientContext context;
//   server->PrepareCall(context);      // deadline + authorization
//   grpc::Status s = stub->GetStats(&context, request, &response);
//   if (!s.ok()) return ReportRpcFailure(*server, s);
//
// The token is sent as `authorization: Bearer TOKEN` metadata on every call
// and is never printed. Thread-safe after Open (Connection is immutable).
#pragma once

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "core/status.h"

namespace placerec::cli {

// The flags every networked subcommand takes.
struct ConnectionFlags {
  std::string server = "127.0.0.1:50051";  // host:port, or any gRPC target URI ($PLACEREC_SERVER when set)
  std::string ca_file;                     // TLS with this CA; insecure without it
  std::string cert_file;                   // client certificate (mutual TLS), with key_file
  std::string key_file;
  std::string token;        // else $PLACEREC_TOKEN
  double timeout_s = 30.0;  // deadline of each call (see Connection)
  std::string map;          // x-placerec-map metadata on every call ($PLACEREC_MAP when set); empty: the default map
  bool json = false;        // machine-readable output

  // Registers the flags above on `command`.
  void Register(CLI::App& command);
};

// An open channel to one server with the call settings of the flags.
class Connection {
 public:
  // Builds the channel (it connects lazily, on the first call). Fails with
  // InvalidArgument for a wrong combination of flags or a token that cannot
  // be sent (a usage error), NotFound for an unreadable certificate file.
  static Result<Connection> Open(const ConnectionFlags& flags);

  const std::string& address() const { return address_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  std::chrono::duration<double> timeout() const { return timeout_; }
  bool json() const { return json_; }

  // A unary call: deadline now + timeout, the token and the map.
  void PrepareCall(grpc::ClientContext& context) const;
  // A long-lived stream: the token and the map only; its liveness is watched by the
  // caller (FrameStream's idle limit, or a person watching loops).
  void PrepareStream(grpc::ClientContext& context) const;

 private:
  std::string address_;
  std::shared_ptr<grpc::Channel> channel_;
  std::chrono::duration<double> timeout_{30.0};
  std::string authorization_;  // "Bearer TOKEN", empty without a token
  std::string map_;            // the x-placerec-map metadata, empty for none
  bool json_ = false;
};

// The upper-case name of a gRPC code ("PERMISSION_DENIED"), or "CODE_N".
std::string GrpcCodeName(int code);

// One line for a failed call, without the "placerec: " prefix:
//   cannot reach server ADDR: <why>          (UNAVAILABLE, or no connection by the deadline)
//   no answer from server ADDR within 30 s   (DEADLINE_EXCEEDED on a connected channel)
//   server refused: CODE: <message>          (anything else)
// The server's message is cut to a bounded length and stripped of control
// characters before it reaches a terminal.
std::string DescribeRpcFailure(const Connection& connection, const grpc::Status& status);

// Writes "PROGRAM: " + DescribeRpcFailure(...) to stderr; returns kExitFailure.
int ReportRpcFailure(const Connection& connection, const grpc::Status& status,
                     const char* program = "placerec");

// Writes Open's error to stderr; kExitUsage for InvalidArgument, else kExitFailure.
int ReportOpenFailure(const Status& status, const char* program = "placerec");

// Runs a command's body, turning any exception that escaped it (out of
// memory, a thread that could not start) into "LABEL: internal error: ..."
// on stderr and kExitFailure: no command ends with an uncaught exception.
int RunCatching(const char* label, const std::function<int()>& body);

// `text` made safe for a terminal line: control characters replaced by '?',
// cut to `max_length` characters with "..." when longer.
std::string SanitizeForTerminal(const std::string& text, std::size_t max_length = 300);

}  // namespace placerec::cli
