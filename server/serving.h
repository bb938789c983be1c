// What both roles of placerec-server do around their gRPC server: the stop
// signals, the port file, the bound address, the health status.
#pragma once

#include <signal.h>

#include <memory>
#include <string>

#include <grpcpp/server.h>

#include "core/status.h"
#include "server/server_options.h"

namespace placerec::server {

// SIGTERM and SIGINT: blocked in every thread (main, before any thread
// starts) and taken by WaitForStopSignal.
sigset_t StopSignals();
// Blocks until SIGTERM or SIGINT; the signal's name.
const char* WaitForStopSignal();

// "HOST:PORT\n", written whole (rename) so a reader never sees half of it.
Status WritePortFile(const std::string& path, const std::string& address);

// The listen address with the port gRPC bound (port 0 picks one).
std::string BoundAddress(const std::string& listen, int port);

// A gRPC server with the health service on options.listen (TLS or not as
// `credentials`), the message and connection limits, serving `service`;
// `port` gets the bound port. Null, logged, when it cannot listen.
std::unique_ptr<grpc::Server> StartGrpcServer(const ServerOptions& options,
                                              const std::shared_ptr<grpc::ServerCredentials>& credentials,
                                              grpc::Service& service, int& port);

// The health service's status, overall and for `service`.
void SetServing(grpc::Server& server, const char* service, bool serving);

}  // namespace placerec::server
