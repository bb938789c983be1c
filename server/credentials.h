// Server transport credentials from the options: TLS with the server's
// certificate, mutual TLS when a client CA is given, or plaintext only when
// --insecure asked for it.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/security/server_credentials.h>

#include "core/status.h"
#include "server/server_options.h"

namespace placerec::server {

// InvalidArgument when a PEM file cannot be read.
Result<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerOptions& options);

// A PEM file's contents; InvalidArgument when it cannot be read or is not PEM.
Result<std::string> ReadPem(const std::string& path);

}  // namespace placerec::server
