#include "tests/server/web_test_support.h"

#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

namespace placerec::testing {
namespace fs = std::filesystem;

bool WebServerProcess::Start(std::vector<std::string> args) {
  const fs::path port_file = dir_ / "http-port";
  fs::remove(port_file);
  if (std::find(args.begin(), args.end(), "--http-listen") == args.end()) {
    args.insert(args.end(), {"--http-listen", "127.0.0.1:0"});
  }
  args.insert(args.end(), {"--http-port-file", port_file.string()});
  if (!process_.Start(args)) return false;
  // The server writes the web view's port file before the gRPC one.
  std::ifstream in(port_file);
  std::getline(in, http_address_);
  return !http_address_.empty();
}

int WebServerProcess::http_port() const {
  return std::stoi(http_address_.substr(http_address_.rfind(':') + 1));
}

std::string HttpReply::Header(const std::string& name) const {
  for (const auto& [key, value] : headers) {
    if (std::equal(key.begin(), key.end(), name.begin(), name.end(),
                   [](char a, char b) { return std::tolower(a) == std::tolower(b); })) {
      return value;
    }
  }
  return {};
}

HttpReply HttpRequest(const std::string& method, const std::string& address, const std::string& path,
                      const std::string& token) {
  httplib::Client client("http://" + address);
  client.set_connection_timeout(5);
  client.set_read_timeout(30);
  httplib::Headers headers;
  if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
  httplib::Result result = method == "GET"      ? client.Get(path, headers)
                           : method == "POST"   ? client.Post(path, headers, "", "text/plain")
                           : method == "PUT"    ? client.Put(path, headers, "", "text/plain")
                           : method == "DELETE" ? client.Delete(path, headers)
                                                : client.Options(path, headers);
  HttpReply reply;
  if (!result) {
    reply.error = httplib::to_string(result.error());
    return reply;
  }
  reply.status = result->status;
  reply.body = result->body;
  reply.headers.insert(result->headers.begin(), result->headers.end());
  return reply;
}

std::string RawHttpExchange(int port, const std::string& request) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  const timeval timeout{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string reply;
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
      write(fd, request.data(), request.size()) == static_cast<ssize_t>(request.size())) {
    char buffer[4096];
    for (ssize_t n; (n = read(fd, buffer, sizeof(buffer))) > 0;) reply.append(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  return reply;
}

std::set<long long> LoopIdsOf(const std::vector<v1::FrameResult>& results) {
  std::set<long long> ids;
  for (const v1::FrameResult& result : results) {
    for (const v1::LoopMatch& loop : result.result().loops()) ids.insert(loop.loop_id());
  }
  return ids;
}

}  // namespace placerec::testing
