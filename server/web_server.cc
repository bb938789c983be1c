#include "server/web_server.h"

#include <httplib.h>
#include <sys/socket.h>

#include <algorithm>
#include <charconv>
#include <chrono>

#include "server/web_routes.h"

namespace placerec::server {
namespace {

constexpr std::size_t kMaxRequestBody = 4096;  // GET only: a body is never read
constexpr time_t kKeepAliveSeconds = 2;        // a page's requests come every 2 s; an idle connection holds a thread
constexpr std::size_t kKeepAliveRequests = 100;
constexpr time_t kReadTimeoutSeconds = 5;
constexpr time_t kWriteTimeoutSeconds = 10;

Result<int> ParsePort(std::string_view text) {
  int port = -1;
  const bool digits = !text.empty() && text.size() <= 5 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits || std::from_chars(text.data(), text.data() + text.size(), port).ec != std::errc() || port > 65535) {
    return InvalidArgumentError("--http-listen: the port must be a number in [0, 65535]");
  }
  return port;
}

Result<std::unique_ptr<httplib::Server>> MakeHttpServer(const ServerOptions& options) {
  if (options.insecure) return std::make_unique<httplib::Server>();
  const TlsOptions& tls = options.tls;
  auto server = std::make_unique<httplib::SSLServer>(
      tls.cert_file.c_str(), tls.key_file.c_str(), tls.client_ca_file.empty() ? nullptr : tls.client_ca_file.c_str());
  if (!server->is_valid()) {
    return InvalidArgumentError("web view: cannot load the TLS certificate, key or client CA");
  }
  return std::unique_ptr<httplib::Server>(std::move(server));
}

void SetLimits(httplib::Server& http, int threads) {
  // httplib asks for its task queue through this hook and owns (deletes) it.
  http.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
  http.set_payload_max_length(kMaxRequestBody);
  http.set_keep_alive_timeout(kKeepAliveSeconds);
  http.set_keep_alive_max_count(kKeepAliveRequests);
  http.set_read_timeout(kReadTimeoutSeconds);
  http.set_write_timeout(kWriteTimeoutSeconds);
  // httplib's default adds SO_REUSEPORT, which would let a second server bind
  // the same port beside this one; SO_REUSEADDR alone still lets a restart
  // bind while old connections linger in TIME_WAIT.
  http.set_socket_options([](socket_t socket) {
    const int yes = 1;
    setsockopt(socket, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  http.set_tcp_nodelay(true);  // small JSON answers go out at once
}

// The port bound, or -1.
int Bind(httplib::Server& http, const HttpAddress& address) {
  if (address.port == 0) return http.bind_to_any_port(address.host);
  return http.bind_to_port(address.host, address.port) ? address.port : -1;
}

std::string HostPort(const HttpAddress& address, int port) {
  const bool v6 = address.host.find(':') != std::string::npos;
  return (v6 ? "[" + address.host + "]" : address.host) + ":" + std::to_string(port);
}

}  // namespace

Result<HttpAddress> ParseHttpListen(std::string_view text) {
  if (text.empty()) return InvalidArgumentError("--http-listen is empty");
  HttpAddress address{"127.0.0.1", 0};
  std::string_view port = text;
  if (text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      return InvalidArgumentError("--http-listen: expected [IPV6]:PORT");
    }
    address.host = std::string(text.substr(1, close - 1));
    port = text.substr(close + 2);
  } else if (const std::size_t colon = text.rfind(':'); colon != std::string_view::npos) {
    if (text.find(':') != colon) return InvalidArgumentError("--http-listen: write an IPv6 host as [HOST]:PORT");
    if (colon > 0) address.host = std::string(text.substr(0, colon));
    port = text.substr(colon + 1);
  }
  if (address.host.empty()) return InvalidArgumentError("--http-listen: empty host");
  const Result<int> number = ParsePort(port);
  if (!number.ok()) return number.status();
  address.port = *number;
  return address;
}

Result<std::unique_ptr<WebServer>> WebServer::Start(const ServerOptions& options, ServiceContext& context) {
  const Result<HttpAddress> address = ParseHttpListen(options.http_listen);
  if (!address.ok()) return address.status();
  Result<std::unique_ptr<httplib::Server>> http = MakeHttpServer(options);
  if (!http.ok()) return http.status();
  SetLimits(**http, options.http_threads);
  RegisterWebRoutes(**http, context);
  const int port = Bind(**http, *address);
  if (port <= 0) return Status(StatusCode::kUnavailable, "web view: cannot listen on " + options.http_listen);
  auto server = std::make_unique<WebServer>(std::move(*http), HostPort(*address, port), !options.insecure);
  // stop() does nothing until the accept loop runs: wait for it (or for its end).
  while (!server->http_->is_running() && !server->listener_ended_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (server->listener_ended_) return InternalError("web view: the accept loop ended at once");
  return server;
}

WebServer::WebServer(std::unique_ptr<httplib::Server> http, std::string address, bool tls)
    : http_(std::move(http)), address_(std::move(address)), tls_(tls), listener_([this] {
        http_->listen_after_bind();
        listener_ended_ = true;
      }) {}

WebServer::~WebServer() {
  http_->stop();
  listener_.join();
}

std::string WebServer::url() const { return (tls_ ? "https://" : "http://") + address_ + "/"; }

}  // namespace placerec::server
