// Issue 17's connection abuse, bounded, against a real server with the
// default options: an HTTP/2 rapid reset (tests/abuse/rapid_reset.py, Debian's
// python3-h2) of 20,000 streams on one connection. Afterwards the server
// answers and its resident memory comes back within 300 MB of before (the
// issue's goal; freed memory is given back by the malloc_trim thread). And
// the deployment that bounds it at its peak too: Debian's nginx in front
// (docker/nginx/front.conf.template), the attacker reconnecting each time
// nginx closes its connection. The long variants (200,000 streams) are
// tests/abuse/measure.sh, by hand.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/server/server_test_support.h"

namespace placerec::testing {
namespace {

constexpr std::size_t kGrowthGoalKb = 300 * 1024;

bool HaveH2() { return std::system("/usr/bin/python3 -c 'import h2' 2>/dev/null") == 0; }

// Runs the attacker to its end; its JSON line, or "" when it failed.
std::string RunRapidReset(const std::string& address, int streams, const std::string& extra = "") {
  const std::string command = "/usr/bin/python3 " PLACEREC_SOURCE_DIR "/tests/abuse/rapid_reset.py " + address +
                              " --streams " + std::to_string(streams) + " --seconds 60 " + extra;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  std::string out;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
  return pclose(pipe) == 0 ? out : "";
}

bool Answers(v1::PlaceRecognition::Stub& stub) {
  v1::GetStatsResponse stats;
  return stub.GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest{}, &stats).ok();
}

TEST(ConnectionAbuse, RapidResetLeavesTheServerAnsweringAndItsMemoryComesBack) {
  if (!HaveH2()) GTEST_SKIP() << "Debian's python3-h2 is not installed (scripts/setup.sh installs it)";
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "r.db").string()})) << server.log();
  auto stub = Connect(server.address());
  ASSERT_TRUE(Answers(*stub));
  const std::size_t before_kb = ProcessMemoryKb(server.pid(), "VmRSS");
  const std::string report = RunRapidReset(server.address(), 20'000);
  ASSERT_NE(report.find("\"streams\""), std::string::npos) << "the attacker failed: " << report;
  EXPECT_TRUE(Answers(*stub)) << "the server must still answer another client";
  // Memory comes back once the trimmer has run (every 5 s): waited for up to 30 s.
  std::size_t after_kb = ProcessMemoryKb(server.pid(), "VmRSS");
  for (int i = 0; i < 30 && after_kb > before_kb + kGrowthGoalKb / 2; ++i) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    after_kb = ProcessMemoryKb(server.pid(), "VmRSS");
  }
  EXPECT_LT(after_kb, before_kb + kGrowthGoalKb) << report << "resident memory " << before_kb << " kB before";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

constexpr char kNginx[] = "/usr/sbin/nginx";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

// nginx from docker/nginx/front.conf.template in front of a server's gRPC
// address `upstream` (and its web listener `web`, which answers nginx's
// auth_request), as a daemon of its own prefix; stopped when this goes.
class NginxFront {
 public:
  NginxFront(const std::filesystem::path& prefix, const std::string& upstream, const std::string& web)
      : prefix_(prefix), port_(UnusedPort()) {
    std::filesystem::create_directories(prefix_);
    std::filesystem::permissions(prefix_, std::filesystem::perms::all);  // its workers may run as nobody
    std::ifstream in(PLACEREC_SOURCE_DIR "/docker/nginx/front.conf.template");
    std::stringstream text;
    text << in.rdbuf();
    std::string conf = Replace(text.str(), "@PREFIX@", prefix_.string());
    conf = Replace(conf, "@LISTEN@", address());
    conf = Replace(conf, "@UPSTREAM@", upstream);
    conf = Replace(conf, "@WEB@", web);
    std::ofstream(prefix_ / "nginx.conf") << conf;
    started_ = port_ != 0 && !text.str().empty() && std::system(Command("").c_str()) == 0;
  }
  ~NginxFront() {
    if (started_) std::system(Command("-s stop").c_str());
  }
  bool started() const { return started_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const {
    std::ifstream in(prefix_ / "error.log");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  std::string Command(const std::string& signal) const {
    const std::string conf = (prefix_ / "nginx.conf").string();
    return std::string(kNginx) + " -p " + prefix_.string() + " -c " + conf + " " + signal + " 2>> " +
           (prefix_ / "stderr").string();
  }

  std::filesystem::path prefix_;
  int port_;
  bool started_ = false;
};

// The server's arguments for a web listener on a free port, and that port's address once it serves.
std::vector<std::string> WebListener(const std::filesystem::path& port_file) {
  return {"--http-listen", "127.0.0.1:0", "--http-port-file", port_file.string()};
}

std::string WebAddress(const std::filesystem::path& port_file) {
  for (int i = 0; i < 100; ++i) {
    std::ifstream in(port_file);
    std::string address;
    if (std::getline(in, address) && !address.empty()) return address;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return "";
}

// Answers through the front, once nginx listens (it starts in the background).
bool AnswersThrough(const std::string& address) {
  auto stub = Connect(address);
  for (int i = 0; i < 50; ++i) {
    if (Answers(*stub)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

TEST(ConnectionAbuse, ThroughNginxARapidResetNeverRaisesTheServersPeak) {
  if (!HaveH2()) GTEST_SKIP() << "Debian's python3-h2 is not installed (scripts/setup.sh installs it)";
  if (!std::filesystem::exists(kNginx)) GTEST_SKIP() << "Debian's nginx is not installed (scripts/setup.sh installs it)";
  TempDir dir;
  ServerProcess server;
  std::vector<std::string> args = WebListener(dir.path() / "http");
  args.insert(args.end(), {"--db", (dir.path() / "r.db").string()});
  ASSERT_TRUE(server.Start(args)) << server.log();
  NginxFront front(dir.path() / "nginx", server.address(), WebAddress(dir.path() / "http"));
  ASSERT_TRUE(front.started()) << front.log();
  ASSERT_TRUE(AnswersThrough(front.address())) << front.log();
  const std::size_t before_kb = ProcessMemoryKb(server.pid(), "VmRSS");
  // From another loopback address, as another host would: nginx's limits are per client address.
  const std::string report = RunRapidReset(front.address(), 20'000, "--reconnect --source 127.0.0.2");
  ASSERT_NE(report.find("\"streams\": 20000"), std::string::npos) << "the attacker failed: " << report;
  EXPECT_EQ(report.find("\"connections\": 1,"), std::string::npos) << "nginx never closed a connection: " << report;
  EXPECT_TRUE(AnswersThrough(front.address())) << "the server must still answer another client: " << front.log();
  const std::size_t peak_kb = ProcessMemoryKb(server.pid(), "VmHWM");
  EXPECT_LT(peak_kb, before_kb + kGrowthGoalKb) << report << "resident memory " << before_kb << " kB before";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

constexpr char kRobotToken[] = "robot-token-0123456789abcdef";
constexpr char kOperatorToken[] = "operator-token-0123456789abcdef";

grpc::Status CallGetStats(const std::string& address, const std::string& token) {
  auto stub = Connect(address);
  auto context = ContextWithDeadline(10);
  if (!token.empty()) context->AddMetadata("authorization", "Bearer " + token);
  v1::GetStatsResponse stats;
  return stub->GetStats(context.get(), v1::GetStatsRequest{}, &stats);
}

// Authentication before work (issue 17, item 3): behind nginx, a call
// without a valid token for its method is refused by nginx's auth_request
// before any of its body reaches the server. 40 unauthenticated SubmitImage
// calls of 8 MB each, at once, leave the server's peak memory where it was
// (they would be 320 MB of messages buffered by gRPC if they reached it),
// and the role table holds through the front.
TEST(ConnectionAbuse, ThroughNginxACallWithoutAValidTokenIsRefusedBeforeItsBody) {
  if (!std::filesystem::exists(kNginx)) GTEST_SKIP() << "Debian's nginx is not installed (scripts/setup.sh installs it)";
  TempDir dir;
  const std::filesystem::path tokens = dir.path() / "tokens";
  std::ofstream(tokens) << kRobotToken << " alpha robot\n" << kOperatorToken << " ops operator\n";
  std::filesystem::permissions(tokens, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  ServerProcess server;
  std::vector<std::string> args = WebListener(dir.path() / "http");
  args.insert(args.end(), {"--db", (dir.path() / "a.db").string(), "--tokens", tokens.string()});
  ASSERT_TRUE(server.Start(args)) << server.log();
  NginxFront front(dir.path() / "nginx", server.address(), WebAddress(dir.path() / "http"));
  ASSERT_TRUE(front.started()) << front.log();
  grpc::Status ok;
  for (int i = 0; i < 50 && !(ok = CallGetStats(front.address(), kOperatorToken)).ok(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(ok.ok()) << ok.error_message() << front.log();
  const grpc::Status anonymous = CallGetStats(front.address(), "");
  EXPECT_EQ(anonymous.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_NE(anonymous.error_message().find("Bearer"), std::string::npos) << anonymous.error_message();
  EXPECT_EQ(CallGetStats(front.address(), "not-a-token-of-this-server").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(CallGetStats(front.address(), kRobotToken).error_code(), grpc::StatusCode::PERMISSION_DENIED);

  const std::size_t before_kb = ProcessMemoryKb(server.pid(), "VmHWM");
  v1::SubmitImageRequest request;
  request.set_robot_id("alpha");
  request.set_capture_time_us(1);
  request.set_image(std::string(8 << 20, '\xff'));
  std::vector<std::thread> callers;
  std::vector<grpc::StatusCode> codes(40, grpc::StatusCode::OK);
  for (std::size_t i = 0; i < codes.size(); ++i) {
    callers.emplace_back([&, i] {
      auto stub = Connect(front.address());
      v1::SubmitImageResponse answer;
      codes[i] = stub->SubmitImage(ContextWithDeadline(30).get(), request, &answer).error_code();
    });
  }
  for (std::thread& t : callers) t.join();
  for (const grpc::StatusCode code : codes) EXPECT_EQ(code, grpc::StatusCode::UNAUTHENTICATED);
  const std::size_t after_kb = ProcessMemoryKb(server.pid(), "VmHWM");
  EXPECT_LT(after_kb, before_kb + 64 * 1024) << "the server's peak grew from " << before_kb << " kB";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

}  // namespace
}  // namespace placerec::testing
