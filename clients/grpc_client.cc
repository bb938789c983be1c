#include "clients/grpc_client.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "clients/commands.h"

namespace placerec::cli {
namespace {

// PEM files are a few KB; anything this large is the wrong file.
constexpr std::streamoff kMaxPemBytes = 1 << 20;
// The longest token we will put in a metadata header.
constexpr std::size_t kMaxTokenLength = 4096;
// Answers can carry a scene's objects and thumbnail; the server bounds what it
// sends (GetStatsResponse.limits), this only has to be above that.
constexpr int kMaxReceiveBytes = 64 << 20;

Result<std::string> ReadPem(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return NotFoundError("cannot read " + std::string(what) + " " + path);
  if (in.tellg() > kMaxPemBytes) {
    return NotFoundError(std::string(what) + " " + path + " is over 1 MB: not a PEM file");
  }
  in.seekg(0);
  std::string text{std::istreambuf_iterator<char>(in), {}};
  if (text.find("-----BEGIN ") == std::string::npos) {
    return NotFoundError(std::string(what) + " " + path + " is not PEM (no -----BEGIN line)");
  }
  return text;
}

// Metadata values must be printable ASCII; a space or newline in a token
// or a map name would also split the header.
Status CheckMetadataValue(const std::string& value, const std::string& what) {
  if (value.size() > kMaxTokenLength) return InvalidArgumentError(what + " is over 4096 characters");
  for (const char c : value) {
    if (c < 0x21 || c > 0x7e) {
      return InvalidArgumentError(what + " must be printable ASCII without spaces");
    }
  }
  return Status::Ok();
}

bool IsLoopback(const std::string& address) {
  for (const char* prefix : {"127.", "localhost", "[::1]", "ipv4:127.", "ipv6:[::1]", "unix:"}) {
    if (address.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

Result<std::shared_ptr<grpc::ChannelCredentials>> MakeCredentials(const ConnectionFlags& flags) {
  if (flags.ca_file.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions tls;
  Result<std::string> ca = ReadPem(flags.ca_file, "CA file");
  if (!ca.ok()) return ca.status();
  tls.pem_root_certs = *ca;
  if (!flags.cert_file.empty()) {
    Result<std::string> cert = ReadPem(flags.cert_file, "certificate");
    if (!cert.ok()) return cert.status();
    Result<std::string> key = ReadPem(flags.key_file, "key");
    if (!key.ok()) return key.status();
    tls.pem_cert_chain = *cert;
    tls.pem_private_key = *key;
  }
  return grpc::SslCredentials(tls);
}

Status CheckFlags(const ConnectionFlags& flags) {
  if (flags.server.empty()) return InvalidArgumentError("--server must not be empty");
  if (flags.cert_file.empty() != flags.key_file.empty()) {
    return InvalidArgumentError("--cert and --key go together");
  }
  if (!flags.cert_file.empty() && flags.ca_file.empty()) {
    return InvalidArgumentError("--cert needs --ca (a client certificate only makes sense over TLS)");
  }
  if (!std::isfinite(flags.timeout_s) || flags.timeout_s <= 0) {
    return InvalidArgumentError("--timeout must be a positive number of seconds");
  }
  return Status::Ok();
}

}  // namespace

void ConnectionFlags::Register(CLI::App& command) {
  command.add_option("--server", server, "the server, host:port (default: $PLACEREC_SERVER, else 127.0.0.1:50051)")
      ->envname("PLACEREC_SERVER")
      ->capture_default_str();
  command.add_option("--ca", ca_file, "use TLS, trusting this CA (PEM); without it the channel is insecure")
      ->check(CLI::ExistingFile);
  command.add_option("--cert", cert_file, "client certificate (PEM) for mutual TLS; needs --key and --ca")
      ->check(CLI::ExistingFile);
  command.add_option("--key", key_file, "the client certificate's private key (PEM)")
      ->check(CLI::ExistingFile);
  command.add_option("--token", token, "bearer token sent with every call (default: $PLACEREC_TOKEN)");
  command.add_option("--timeout", timeout_s, "seconds to wait for each answer")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
  command.add_option("--map", map,
                     "the map every call is of, sent as x-placerec-map metadata (default: $PLACEREC_MAP, else the "
                     "server's default map)")
      ->envname("PLACEREC_MAP");
  command.add_flag("--json", json, "print JSON instead of text");
}

Result<Connection> Connection::Open(const ConnectionFlags& flags) {
  if (Status s = CheckFlags(flags); !s.ok()) return s;
  std::string token = flags.token;
  if (token.empty()) {
    if (const char* from_env = std::getenv("PLACEREC_TOKEN")) token = from_env;
  }
  if (Status s = CheckMetadataValue(token, "the token"); !s.ok()) return s;
  if (Status s = CheckMetadataValue(flags.map, "--map"); !s.ok()) return s;
  Result<std::shared_ptr<grpc::ChannelCredentials>> credentials = MakeCredentials(flags);
  if (!credentials.ok()) return credentials.status();
  if (!token.empty() && flags.ca_file.empty() && !IsLoopback(flags.server)) {
    std::cerr << "placerec: warning: sending the token to " << flags.server << " without TLS (no --ca)\n";
  }
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(kMaxReceiveBytes);
  Connection connection;
  connection.address_ = flags.server;
  connection.channel_ = grpc::CreateCustomChannel(flags.server, *credentials, arguments);
  connection.timeout_ = std::chrono::duration<double>(flags.timeout_s);
  connection.authorization_ = token.empty() ? std::string() : "Bearer " + token;
  connection.map_ = flags.map;
  connection.json_ = flags.json;
  return connection;
}

void Connection::PrepareCall(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::duration_cast<std::chrono::system_clock::duration>(timeout_));
  PrepareStream(context);
}

void Connection::PrepareStream(grpc::ClientContext& context) const {
  if (!authorization_.empty()) context.AddMetadata("authorization", authorization_);
  if (!map_.empty()) context.AddMetadata("x-placerec-map", map_);
}

std::string GrpcCodeName(int code) {
  static constexpr std::array<const char*, 17> kNames = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  if (code >= 0 && code < static_cast<int>(kNames.size())) return kNames[static_cast<std::size_t>(code)];
  return "CODE_" + std::to_string(code);
}

std::string SanitizeForTerminal(const std::string& text, std::size_t max_length) {
  std::string out;
  out.reserve(std::min(text.size(), max_length + 3));
  for (const char c : text) {
    if (out.size() == max_length) {
      out += "...";
      break;
    }
    const auto byte = static_cast<unsigned char>(c);
    out += (byte < 0x20 || byte == 0x7f) ? '?' : c;
  }
  return out;
}

std::string DescribeRpcFailure(const Connection& connection, const grpc::Status& status) {
  const std::string message = SanitizeForTerminal(status.error_message());
  std::ostringstream line;
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    line << "cannot reach server " << connection.address() << ": " << message;
  } else if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    const bool connected = connection.channel()->GetState(false) == GRPC_CHANNEL_READY;
    line << (connected ? "no answer from server " : "cannot reach server ") << connection.address()
         << (connected ? " within " : ": no connection within ") << connection.timeout().count() << " s";
  } else {
    line << "server refused: " << GrpcCodeName(status.error_code()) << ": " << message;
  }
  return line.str();
}

int ReportRpcFailure(const Connection& connection, const grpc::Status& status, const char* program) {
  std::cerr << program << ": " << DescribeRpcFailure(connection, status) << "\n";
  return kExitFailure;
}

int RunCatching(const char* label, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::cerr << label << ": internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << label << ": internal error\n";
  }
  return kExitFailure;
}

int ReportOpenFailure(const Status& status, const char* program) {
  std::cerr << program << ": " << status.message() << "\n";
  return status.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
}

}  // namespace placerec::cli
