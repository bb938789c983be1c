// placerec-load against a real server: small bounded runs in each mode whose
// JSON counts add up and match what the server stored.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/clients/cli_runner.h"
#include "tests/clients/json_lines.h"
#include "tests/server_process.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

double SumOf(const Struct& counts) {
  double sum = 0;
  for (const auto& [code, n] : counts.fields()) sum += n.number_value();
  return sum;
}

void ExpectCountsAddUp(const Struct& j, double frames_due) {
  const Struct& dropped = Object(j, "dropped");
  EXPECT_EQ(Number(j, "due"), frames_due);
  EXPECT_EQ(Number(j, "sent") + SumOf(dropped), Number(j, "due"));
  EXPECT_EQ(SumOf(Object(j, "answers")) + Number(j, "unanswered"), Number(j, "sent"));
  EXPECT_EQ(Number(Object(j, "answers"), "OK"), Number(j, "accepted"));
  // Every accepted frame is stored as a scene or rehearsed into one (the
  // load client sends the same photos again and again).
  const auto added = [&](const char* key) {
    return Number(Object(j, "server_after"), key) - Number(Object(j, "server_before"), key);
  };
  EXPECT_EQ(added("scenes") + added("rehearsed_frames"), Number(j, "accepted"));
  const Struct& latency = Object(j, "latency_ms");
  EXPECT_GT(Number(latency, "p50"), 0);
  EXPECT_LE(Number(latency, "p50"), Number(latency, "p95"));
  EXPECT_LE(Number(latency, "p95"), Number(latency, "p99"));
  EXPECT_LE(Number(latency, "p99"), Number(latency, "max"));
  EXPECT_GT(Number(j, "accepted_per_s"), 0);
}

TEST(LoadTest, SmallRunsInEachModeGiveCountsThatAddUp) {
  PLACEREC_REQUIRE_DATA();
  const ScratchDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "load.db").string(), "--workers", "2"})) << server.log();
  const std::string sequence = *DataRoot() + "/strecha-768/castle-P30/sequence.txt";
  struct Mode {
    std::vector<std::string> args;
    double due;
  };
  const std::vector<Mode> modes = {
      {{"--robots", "2", "--frames", "2"}, 4},                            // closed loop, one stream per robot
      {{"--robots", "2", "--frames", "1", "--unary"}, 2},                 // closed loop, SubmitImage
      {{"--robots", "1", "--frames", "3", "--rate", "4"}, 3},             // open loop on a stream
      {{"--robots", "1", "--frames", "2", "--rate", "4", "--unary"}, 2},  // open loop, SubmitImage
  };
  for (const Mode& mode : modes) {
    std::vector<std::string> args = {"--server", server.address(), "--sequence", sequence, "--json"};
    args.insert(args.end(), mode.args.begin(), mode.args.end());
    const CliResult r = RunCli("placerec-load", args);
    ASSERT_EQ(r.exit_code, 0) << r.err << server.log();
    SCOPED_TRACE(r.out);
    const Struct j = JsonObject(r.out);
    ExpectCountsAddUp(j, mode.due);
    EXPECT_GE(Number(j, "accepted"), 1);
  }
}

TEST(LoadTest, TextReportNamesEveryFigure) {
  PLACEREC_REQUIRE_DATA();
  const ScratchDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "load.db").string()})) << server.log();
  const CliResult r =
      RunCli("placerec-load", {"--server", server.address(), "--sequence",
                               *DataRoot() + "/strecha-768/castle-P30/sequence.txt", "--frames", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* figure : {"accepted 1 (", "latency of accepted frames (ms): p50 ", "answers: OK 1;",
                             "dropped at the client", "stream errors: none", "server: scenes 0 -> 1"}) {
    EXPECT_NE(r.out.find(figure), std::string::npos) << figure << " missing from:\n" << r.out;
  }
}

}  // namespace
}  // namespace placerec::testing
