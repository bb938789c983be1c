// What the networked subcommands do when things go wrong: nothing listening,
// a wrong command line, a refused token, an unknown scene. One clear line on
// stderr and the documented exit code, never a crash.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "tests/clients/cli_runner.h"
#include "tests/clients/json_lines.h"
#include "tests/server_process.h"

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

TEST(CliErrorsTest, NothingListeningIsOneClearLineAndExitCode1) {
  const ScratchDir dir;
  const fs::path image = dir.path() / "frame.jpg";
  std::ofstream(image) << "bytes";
  const std::string server = "127.0.0.1:" + std::to_string(UnusedPort());
  const std::vector<std::vector<std::string>> commands = {
      {"stats"},
      {"health"},
      {"scene", "1"},
      {"loops"},
      {"loops", "--follow"},
      {"query", image.string()},
      {"submit", "--robot", "r1", image.string()},
      {"show-loop", "1", "2", "--out", (dir.path() / "x.png").string()}};
  for (std::vector<std::string> args : commands) {
    args.insert(args.end(), {"--server", server, "--timeout", "5"});
    const CliResult r = RunCli("placerec", args);
    EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.err;
    EXPECT_NE(r.err.find("placerec: cannot reach server " + server + ": "), std::string::npos)
        << args[0] << ": " << r.err;
    EXPECT_LE(Lines(r.err), 2) << args[0] << " said more than a line or two:\n" << r.err;
  }
  const CliResult load =
      RunCli("placerec-load", {"--server", server, "--sequence", image.string(), "--frames", "1"});
  EXPECT_EQ(load.exit_code, 1) << load.err;  // "frame.jpg" is no sequence file: it fails before connecting
}

TEST(CliErrorsTest, PlacerecServerIsTheDefaultServerAndServerOverridesIt) {
  const std::string from_env = "127.0.0.1:" + std::to_string(UnusedPort());
  const std::string from_flag = "127.0.0.1:" + std::to_string(UnusedPort());
  const CliResult env = RunCli("placerec", {"stats", "--timeout", "5"}, {"PLACEREC_SERVER=" + from_env});
  EXPECT_EQ(env.exit_code, 1) << env.err;
  EXPECT_NE(env.err.find("cannot reach server " + from_env + ": "), std::string::npos) << env.err;
  const CliResult flag =
      RunCli("placerec", {"stats", "--timeout", "5", "--server", from_flag}, {"PLACEREC_SERVER=" + from_env});
  EXPECT_EQ(flag.exit_code, 1) << flag.err;
  EXPECT_NE(flag.err.find("cannot reach server " + from_flag + ": "), std::string::npos) << flag.err;
}

TEST(CliErrorsTest, AWrongCommandLineIsExitCode2) {
  const ScratchDir dir;
  const fs::path file = dir.path() / "file.txt";
  std::ofstream(file) << "x";
  const std::vector<std::vector<std::string>> placerec = {
      {"stats", "--timeout", "-1"},
      {"stats", "--no-such-flag"},
      {"scene", "abc"},
      {"scene", "0"},
      {"scene"},
      {"submit"},
      {"submit", file.string()},                                               // IMAGES without --robot
      {"submit", "--robot", "r", "--sequence", file.string(), file.string()},  // both
      {"submit", "--sequence", file.string(), "--start-time", "yesterday"},
      {"loops", "--since", "yesterday"},
      {"loops", "--since", "2026-02-30T00:00:00Z"},
      {"loops", "--follow", "--until", "1797292800"},
      {"query"},
      {"query", "/no/such/photo.jpg"},
      {"query", file.string(), "--max-results", "0"},
      {"show-loop", "1", "2"},
      {"show-loop", "1", "2", "--out", (dir.path() / "x.unknown").string()},
      {"stats", "--cert", file.string()},
      {"stats", "--token", "has space"},
      {"no-such-command"},
  };
  for (const std::vector<std::string>& args : placerec) {
    const CliResult r = RunCli("placerec", args);
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << (args.size() > 1 ? args[1] : "") << ": " << r.err;
    EXPECT_FALSE(r.err.empty());
  }
  const std::vector<std::vector<std::string>> load = {
      {"--sequence", file.string()},  // neither --duration nor --frames
      {"--sequence", file.string(), "--frames", "1", "--robots", "0"},
      {"--sequence", file.string(), "--duration", "7200"},
      {"--sequence", file.string(), "--frames", "1", "--unary", "--window", "2"},
      {"--frames", "1"},
  };
  for (const std::vector<std::string>& args : load) {
    const CliResult r = RunCli("placerec-load", args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
  }
}

class ServerErrorsTest : public ::testing::Test {
 protected:
  static constexpr const char* kOperatorToken = "operator-token-0123456789";
  static constexpr const char* kRobotToken = "robot-token-0123456789ab";

  void SetUp() override {
    const fs::path tokens = dir_.path() / "tokens";
    std::ofstream(tokens) << kOperatorToken << " night-shift operator\n" << kRobotToken << " r1 robot\n";
    ASSERT_TRUE(server_.Start({"--db", (dir_.path() / "t.db").string(), "--tokens", tokens.string()}))
        << server_.log();
  }

  CliResult Placerec(std::vector<std::string> args, const std::vector<std::string>& env = {}) {
    args.insert(args.end(), {"--server", server_.address()});
    return RunCli("placerec", args, env);
  }

  ScratchDir dir_;
  ServerProcess server_;
};

TEST_F(ServerErrorsTest, TokensAreSentFromTheFlagOrTheEnvironmentAndNeverPrinted) {
  const CliResult none = Placerec({"stats"});
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("placerec: server refused: UNAUTHENTICATED: "), std::string::npos) << none.err;

  const CliResult robot = Placerec({"stats", "--token", kRobotToken});
  EXPECT_EQ(robot.exit_code, 1);
  EXPECT_NE(robot.err.find("placerec: server refused: PERMISSION_DENIED: "), std::string::npos) << robot.err;
  EXPECT_EQ(robot.err.find(kRobotToken), std::string::npos) << "the token was printed";

  const CliResult flag = Placerec({"stats", "--token", kOperatorToken, "--json"});
  EXPECT_EQ(flag.exit_code, 0) << flag.err;
  EXPECT_EQ(Number(JsonObject(flag.out), "scenes"), 0);

  const CliResult env = Placerec({"stats"}, {std::string("PLACEREC_TOKEN=") + kOperatorToken});
  EXPECT_EQ(env.exit_code, 0) << env.err;
  EXPECT_EQ(env.out.find(kOperatorToken), std::string::npos);
  EXPECT_EQ(env.err.find(kOperatorToken), std::string::npos);

  // The health service answers everyone: it is what orchestrators probe.
  const CliResult health = Placerec({"health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_EQ(health.out, "SERVING\n");
}

TEST_F(ServerErrorsTest, AnUnknownSceneIsNotFound) {
  const CliResult r = Placerec({"scene", "999", "--token", kOperatorToken});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("placerec: server refused: NOT_FOUND: "), std::string::npos) << r.err;
}

}  // namespace
}  // namespace placerec::testing
