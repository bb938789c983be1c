// Issue 17's connection abuse, bounded, against a real server with the
// default options: an HTTP/2 rapid reset (tests/abuse/rapid_reset.py, Debian's
// python3-h2) of 20,000 streams on one connection. Afterwards the server
// answers and its resident memory comes back within 300 MB of before (the
// issue's goal; freed memory is given back by the malloc_trim thread). The
// long variant (200,000 streams) is tests/abuse/measure.sh, by hand.
#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

#include "tests/server/server_test_support.h"

namespace placerec::testing {
namespace {

constexpr std::size_t kGrowthGoalKb = 300 * 1024;

bool HaveH2() { return std::system("/usr/bin/python3 -c 'import h2' 2>/dev/null") == 0; }

// Runs the attacker to its end; its JSON line, or "" when it failed.
std::string RunRapidReset(const std::string& address, int streams) {
  const std::string command = "/usr/bin/python3 " PLACEREC_SOURCE_DIR "/tests/abuse/rapid_reset.py " + address +
                              " --streams " + std::to_string(streams) + " --seconds 60";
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

}  // namespace
}  // namespace placerec::testing
