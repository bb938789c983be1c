// The fleet operator's web view (server/README.md, "Web view"): an HTTP
// server beside the gRPC one, serving the page compiled into the binary and
// the JSON it reads. Read-only, with the operator RPCs' role check and the
// gRPC port's TLS options. The HTTP is cpp-httplib's (Debian
// libcpp-httplib-dev).
//
//   Result<std::unique_ptr<WebServer>> web = WebServer::Start(options, context);
//   spdlog::info("web view on {}", (*web)->url());
//   web->reset();   // stops serving; in-flight requests finish first
//
// Thread-safe: requests are served on the server's own pool of threads.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

#include "core/status.h"
#include "server/server_options.h"
#include "server/service_context.h"

namespace httplib {
class Server;
}

namespace placerec::server {

struct HttpAddress {
  std::string host;  // an IPv4 or IPv6 address or a host name, without brackets
  int port = 0;      // 0: the kernel picks one
};

// --http-listen: "HOST:PORT", "[V6]:PORT", or a bare "PORT" / ":PORT" for
// 127.0.0.1 (loopback unless a host is named). InvalidArgument otherwise.
Result<HttpAddress> ParseHttpListen(std::string_view text);

class WebServer {
 public:
  // Binds options.http_listen and starts serving: TLS with the gRPC port's
  // certificate (and client CA) unless options.insecure. InvalidArgument
  // for a certificate or key that does not load, Unavailable when the
  // address cannot be bound.
  static Result<std::unique_ptr<WebServer>> Start(const ServerOptions& options, ServiceContext& context);
  // Serves `http`, already bound to `address`, on a thread of its own (Start's part).
  WebServer(std::unique_ptr<httplib::Server> http, std::string address, bool tls);
  ~WebServer();  // stops and joins
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // "HOST:PORT" as bound (the port picked when 0 was asked for).
  const std::string& address() const { return address_; }
  // "http://HOST:PORT/" or "https://...".
  std::string url() const;

 private:
  std::unique_ptr<httplib::Server> http_;
  const std::string address_;
  const bool tls_;
  std::atomic<bool> listener_ended_{false};  // the accept loop has returned
  std::thread listener_;                     // runs the accept loop until the destructor stops it
};

}  // namespace placerec::server
