#include "server/credentials.h"

#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>

#include <grpcpp/security/server_credentials.h>

namespace placerec::server {

Result<std::string> ReadPem(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgumentError("cannot read " + path);
  std::stringstream contents;
  contents << in.rdbuf();
  if (contents.str().find("-----BEGIN") == std::string::npos) return InvalidArgumentError(path + " is not PEM");
  return contents.str();
}

Result<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerOptions& options) {
  if (options.insecure) {
    spdlog::warn("serving plaintext without TLS (--insecure): anyone who can reach {} can read the traffic",
                 options.listen);
    return grpc::InsecureServerCredentials();
  }
  const Result<std::string> cert = ReadPem(options.tls.cert_file);
  if (!cert.ok()) return cert.status();
  const Result<std::string> key = ReadPem(options.tls.key_file);
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({*key, *cert});
  if (!options.tls.client_ca_file.empty()) {
    const Result<std::string> ca = ReadPem(options.tls.client_ca_file);
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *ca;
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(ssl);
}

}  // namespace placerec::server
