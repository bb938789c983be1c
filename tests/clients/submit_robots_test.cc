// `placerec submit` with several robots, a robot filter, explicit start times,
// loose image files and frames the server refuses.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "tests/clients/cli_runner.h"
#include "tests/clients/json_lines.h"
#include "tests/server_process.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;

class SubmitRobotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PLACEREC_REQUIRE_DATA();
    ASSERT_TRUE(server_.Start({"--db", (dir_.path() / "fleet.db").string(), "--workers", "2"}))
        << server_.log();
  }

  CliResult Placerec(std::vector<std::string> args) {
    args.insert(args.end(), {"--server", server_.address()});
    return RunCli("placerec", args);
  }

  // The first `count` frames of the fleet sequence (both robots), with
  // absolute paths, as a sequence file of the test's.
  fs::path FleetPrefix(int count) {
    Result<std::vector<SequenceFrame>> frames = ReadSequence(*DataRoot() + "/strecha-768/fleet/sequence.txt");
    EXPECT_TRUE(frames.ok()) << frames.status().message();
    const fs::path file = dir_.path() / "fleet-prefix.txt";
    std::ofstream out(file);
    for (int i = 0; frames.ok() && i < count; ++i) {
      const SequenceFrame& f = (*frames)[static_cast<std::size_t>(i)];
      out << f.index << " " << fs::absolute(f.path).string() << " " << f.robot.value << " " << f.time << "\n";
    }
    return file;
  }

  ScratchDir dir_;
  ServerProcess server_;
};

void SetModificationTime(const fs::path& path, std::int64_t time_us) {
  const timespec times[2] = {{time_us / 1000000, (time_us % 1000000) * 1000},
                             {time_us / 1000000, (time_us % 1000000) * 1000}};
  ASSERT_EQ(utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
}

TEST_F(SubmitRobotsTest, EachRobotOfASequenceHasItsOwnStreamAndTheFilterKeepsOne) {
  const fs::path prefix = FleetPrefix(6);  // alpha, bravo, alpha, bravo, ...
  const CliResult alpha = Placerec(
      {"submit", "--sequence", prefix.string(), "--robot", "alpha", "--start-time", "1797000000", "--json"});
  ASSERT_EQ(alpha.exit_code, 0) << alpha.err;
  const std::vector<Struct> alpha_lines = JsonLines(alpha.out);
  ASSERT_EQ(alpha_lines.size(), 3u);
  for (const Struct& line : alpha_lines) EXPECT_EQ(Text(line, "robot_id"), "alpha");

  const CliResult both =
      Placerec({"submit", "--sequence", prefix.string(), "--start-time", "2026-12-15T00:00:00Z", "--json"});
  ASSERT_EQ(both.exit_code, 0) << both.err;
  const std::vector<Struct> lines = JsonLines(both.out);
  ASSERT_EQ(lines.size(), 6u);
  std::map<std::string, std::vector<double>> scenes_of_robot;
  for (const Struct& line : lines)
    scenes_of_robot[Text(line, "robot_id")].push_back(Number(line, "scene_id"));
  ASSERT_EQ(scenes_of_robot.size(), 2u);
  for (const auto& [robot, scenes] : scenes_of_robot) {
    EXPECT_EQ(scenes.size(), 3u) << robot;
    EXPECT_TRUE(std::is_sorted(scenes.begin(), scenes.end()))
        << robot << "'s frames were stored out of order";
  }
  // The second pass of alpha's frames is the same place as the first.
  for (const Struct& line : lines) {
    if (Text(line, "robot_id") == "alpha") {
      EXPECT_FALSE(Flag(line, "new_place")) << Text(line, "input");
    }
  }

  // Alpha's first frame (t = 0) is its smallest scene id of this pass.
  const double alpha_first =
      *std::min_element(scenes_of_robot["alpha"].begin(), scenes_of_robot["alpha"].end());
  const CliResult scene = Placerec({"scene", std::to_string(static_cast<long long>(alpha_first)), "--json"});
  ASSERT_EQ(scene.exit_code, 0) << scene.err;
  EXPECT_EQ(Number(JsonObject(scene.out), "capture_time_us"), 1797292800000000.0)  // 2026-12-15T00:00:00Z
      << "the first frame (t = 0) is captured at --start-time";
  const CliResult stats = Placerec({"stats", "--json"});
  EXPECT_EQ(Number(JsonObject(stats.out), "robots"), 2);
  EXPECT_EQ(Number(JsonObject(stats.out), "scenes"), 9);
  EXPECT_GT(Number(JsonObject(stats.out), "sqlite_memory_bytes"), 0) << "the server's SQLite caches are reported";
}

TEST_F(SubmitRobotsTest, ImagesCarryTheirModificationTimesAndRefusedFramesFailTheRun) {
  const std::string castle = *DataRoot() + "/strecha-768/castle-P30/images/";
  const fs::path first = dir_.path() / "first.jpg", second = dir_.path() / "second.jpg";
  fs::copy_file(castle + "0003.jpg", first);
  fs::copy_file(castle + "0004.jpg", second);
  const std::int64_t t0 = 1797292800000000;  // 2026-12-15T00:00:00Z
  SetModificationTime(first, t0);
  SetModificationTime(second, t0 + 10000000);

  const CliResult ok = Placerec({"submit", "--robot", "cam", first.string(), second.string(), "--json"});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const std::vector<Struct> lines = JsonLines(ok.out);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(Text(lines[0], "input"), first.string());
  EXPECT_LT(Number(lines[0], "scene_id"), Number(lines[1], "scene_id"));
  const CliResult scene =
      Placerec({"scene", std::to_string(static_cast<long long>(Number(lines[1], "scene_id"))), "--json"});
  EXPECT_EQ(Number(JsonObject(scene.out), "capture_time_us"), static_cast<double>(t0 + 10000000));

  // Not an image, then a good frame: the first is refused on its own, the
  // stream goes on, and the run fails.
  const fs::path text = dir_.path() / "notes.jpg";
  std::ofstream(text) << "not a photo\n";
  const fs::path third = dir_.path() / "third.jpg";
  fs::copy_file(castle + "0005.jpg", third);
  SetModificationTime(text, t0 + 20000000);
  SetModificationTime(third, t0 + 30000000);
  const CliResult mixed = Placerec({"submit", "--robot", "cam", text.string(), third.string(), "--json"});
  EXPECT_EQ(mixed.exit_code, 1);
  const std::vector<Struct> mixed_lines = JsonLines(mixed.out);
  ASSERT_EQ(mixed_lines.size(), 2u);
  EXPECT_EQ(Text(Object(mixed_lines[0], "error"), "code"), "INVALID_ARGUMENT");
  EXPECT_GT(Number(mixed_lines[1], "scene_id"), Number(lines[1], "scene_id"));
  EXPECT_NE(mixed.err.find("1 failed"), std::string::npos) << mixed.err;

  // Without --json: a line per failure on stderr and the totals on stdout.
  SetModificationTime(text, t0 + 40000000);
  const CliResult human = Placerec({"submit", "--robot", "cam", text.string()});
  EXPECT_EQ(human.exit_code, 1);
  EXPECT_NE(human.err.find(text.string() + ": INVALID_ARGUMENT"), std::string::npos) << human.err;
  EXPECT_NE(human.out.find("submitted 1 frames for 1 robot: 0 stored"), std::string::npos) << human.out;
}

}  // namespace
}  // namespace placerec::testing
