// What the web view's tests share: a real server with its web view on a
// loopback port the kernel picks, plain HTTP requests to it (cpp-httplib's
// client), and the loops a stream reported.
//
//   WebServerProcess server(dir);
//   ASSERT_TRUE(server.Start({"--db", db})) << server.log();
//   HttpReply reply = HttpGet(server.http_address(), "/api/stats", token);
#pragma once

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "placerec/v1/placerec.grpc.pb.h"
#include "tests/server_process.h"

namespace placerec::testing {

// A placerec-server with --http-listen (127.0.0.1:0 unless the arguments
// name an address) and --http-port-file in `dir`.
class WebServerProcess {
 public:
  explicit WebServerProcess(std::filesystem::path dir) : dir_(std::move(dir)) {}

  // As ServerProcess::Start; then reads the web view's bound address.
  bool Start(std::vector<std::string> args);
  int Terminate() { return process_.Terminate(); }

  const std::string& address() const { return process_.address(); }  // gRPC
  const std::string& http_address() const { return http_address_; }   // "127.0.0.1:PORT"
  int http_port() const;
  std::string log() const { return process_.log(); }

 private:
  std::filesystem::path dir_;
  ServerProcess process_;
  std::string http_address_;
};

struct HttpReply {
  int status = 0;                                 // 0 when no answer came (error says why)
  std::string body;
  std::multimap<std::string, std::string> headers;
  std::string error;
  std::string Header(const std::string& name) const;  // first value, "" when absent (case as sent)
};

// One request to http://address; `token` (when set) as `Authorization: Bearer TOKEN`.
HttpReply HttpRequest(const std::string& method, const std::string& address, const std::string& path,
                      const std::string& token = {});
inline HttpReply HttpGet(const std::string& address, const std::string& path, const std::string& token = {}) {
  return HttpRequest("GET", address, path, token);
}

// Writes `request` as it is to 127.0.0.1:port over a plain socket and
// returns all that comes back until the server closes (or is silent for
// 10 s): for
// requests no HTTP client would send.
std::string RawHttpExchange(int port, const std::string& request);

// The loop ids in a stream's answers.
std::set<long long> LoopIdsOf(const std::vector<v1::FrameResult>& results);

}  // namespace placerec::testing
