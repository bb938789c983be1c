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

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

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

// A loopback port nobody listens on now.
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof a;
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), size) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size) != 0) {
    if (fd >= 0) close(fd);
    return 0;
  }
  close(fd);
  return ntohs(a.sin_port);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

// nginx from docker/nginx/front.conf.template in front of `upstream`, as a
// daemon of its own prefix; stopped when this goes.
class NginxFront {
 public:
  NginxFront(const std::filesystem::path& prefix, const std::string& upstream)
      : prefix_(prefix), port_(FreePort()) {
    std::filesystem::create_directories(prefix_);
    std::filesystem::permissions(prefix_, std::filesystem::perms::all);  // its workers may run as nobody
    std::ifstream in(PLACEREC_SOURCE_DIR "/docker/nginx/front.conf.template");
    std::stringstream text;
    text << in.rdbuf();
    std::string conf = Replace(text.str(), "@PREFIX@", prefix_.string());
    conf = Replace(conf, "@LISTEN@", address());
    conf = Replace(conf, "@UPSTREAM@", upstream);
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
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "r.db").string()})) << server.log();
  NginxFront front(dir.path() / "nginx", server.address());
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

}  // namespace
}  // namespace placerec::testing
