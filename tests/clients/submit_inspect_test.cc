// The networked subcommands end to end against a real placerec-server: castle-P30
// submitted with `placerec submit --json`, then every inspecting subcommand
// checked against what submit reported, and `loops --follow` watching new
// loops live.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/sequence.h"
#include "tests/clients/cli_runner.h"
#include "tests/clients/json_lines.h"
#include "tests/server_process.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;

// (loop id, scene that closed it, earlier scene)
using LoopKey = std::tuple<long long, long long, long long>;

struct Submitted {
  std::map<int, long long> scene_of_frame;  // sequence index -> scene id
  std::set<LoopKey> loops;
};

class SubmitInspectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PLACEREC_REQUIRE_DATA();
    sequence_ = *DataRoot() + "/strecha-768/castle-P30/sequence.txt";
    Result<std::vector<SequenceFrame>> frames = ReadSequence(sequence_);
    ASSERT_TRUE(frames.ok()) << frames.status().message();
    for (const SequenceFrame& frame : *frames) {
      index_of_path_[frame.path] = frame.index;
      path_of_index_[frame.index] = frame.path;
    }
    ASSERT_TRUE(StartServer()) << server_.log();
  }

  // On a fixed port, so a restarted server is where its clients left it.
  bool StartServer() {
    return server_.Start(
        {"--db", (dir_.path() / "castle.db").string(), "--workers", "2", "--listen", listen_});
  }

  CliResult Placerec(std::vector<std::string> args) {
    args.insert(args.end(), {"--server", server_.address()});
    return RunCli("placerec", args);
  }

  // `placerec submit --json` of the castle: one line per frame, in order for
  // one robot, each a stored scene with a larger id than the last.
  Submitted SubmitCastle() {
    const CliResult r = Placerec({"submit", "--sequence", sequence_, "--json"});
    EXPECT_EQ(r.exit_code, 0) << r.err << server_.log();
    const std::vector<Struct> lines = JsonLines(r.out);
    EXPECT_EQ(lines.size(), index_of_path_.size());
    Submitted submitted;
    long long last_scene = 0;
    for (const Struct& line : lines) {
      EXPECT_EQ(Text(line, "robot_id"), "r1");
      EXPECT_EQ(line.fields().count("error"), 0u) << "frame refused: " << Text(line, "input");
      const long long scene = static_cast<long long>(Number(line, "scene_id"));
      EXPECT_GT(scene, last_scene);
      last_scene = scene;
      submitted.scene_of_frame[index_of_path_.at(Text(line, "input"))] = scene;
      EXPECT_EQ(Flag(line, "new_place"), List(line, "loops").values_size() == 0);
      for (const auto& loop : List(line, "loops").values()) {
        const Struct& match = loop.struct_value();
        EXPECT_EQ(Text(match, "robot_id"), "r1");
        EXPECT_GT(Number(match, "score"), 0.0);
        EXPECT_LE(Number(match, "score"), 1.0);
        submitted.loops.insert({static_cast<long long>(Number(match, "loop_id")), scene,
                                static_cast<long long>(Number(match, "scene_id"))});
      }
    }
    return submitted;
  }

  std::string sequence_;
  std::map<std::string, int> index_of_path_;
  std::map<int, std::string> path_of_index_;
  ScratchDir dir_;
  const std::string listen_ = "127.0.0.1:" + std::to_string(UnusedPort());
  ServerProcess server_;
};

// The loop the castle is known for: one of its last frames (25-29) back on
// one of its first (0-9), as (closing scene, earlier scene).
std::pair<long long, long long> LoopClosure(const Submitted& s) {
  std::map<long long, int> frame_of_scene;
  for (const auto& [frame, scene] : s.scene_of_frame) frame_of_scene[scene] = frame;
  for (const auto& [id, closing, earlier] : s.loops) {
    if (frame_of_scene[closing] >= 25 && frame_of_scene[earlier] <= 9) return {closing, earlier};
  }
  return {0, 0};
}

std::set<LoopKey> ListedLoops(const CliResult& r) {
  std::set<LoopKey> loops;
  for (const Struct& line : JsonLines(r.out)) {
    loops.insert({static_cast<long long>(Number(line, "loop_id")),
                  static_cast<long long>(Number(line, "scene_id")),
                  static_cast<long long>(Number(Object(line, "matched"), "scene_id"))});
  }
  return loops;
}

TEST_F(SubmitInspectTest, EveryCommandAgreesWithWhatSubmitReported) {
  const Submitted submitted = SubmitCastle();
  ASSERT_FALSE(HasFailure());
  const auto [closing, earlier] = LoopClosure(submitted);
  ASSERT_NE(closing, 0) << "the castle's loop (a frame of 25-29 on one of 0-9) was not reported";

  // stats: the counts of what was stored.
  const CliResult stats = Placerec({"stats", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  const Struct s = JsonObject(stats.out);
  EXPECT_EQ(Number(s, "scenes"), 30);
  EXPECT_EQ(Number(s, "robots"), 1);
  EXPECT_EQ(Number(s, "loops"), static_cast<double>(submitted.loops.size()));

  // loops: exactly the loops submit reported.
  const CliResult loops = Placerec({"loops", "--json"});
  ASSERT_EQ(loops.exit_code, 0) << loops.err;
  EXPECT_EQ(ListedLoops(loops), submitted.loops);
  const CliResult other_robot = Placerec({"loops", "--json", "--robot", "nobody"});
  ASSERT_EQ(other_robot.exit_code, 0) << other_robot.err;
  EXPECT_TRUE(other_robot.out.empty()) << other_robot.out;

  // scene: the closing frame's scene, and its thumbnail.
  const fs::path thumbnail = dir_.path() / "closing.jpg";
  const CliResult scene =
      Placerec({"scene", std::to_string(closing), "--json", "--thumbnail", thumbnail.string()});
  ASSERT_EQ(scene.exit_code, 0) << scene.err;
  const Struct sc = JsonObject(scene.out);
  EXPECT_EQ(Number(sc, "scene_id"), closing);
  EXPECT_EQ(Text(sc, "robot_id"), "r1");
  EXPECT_EQ(Number(sc, "width"), 768);
  EXPECT_EQ(Number(sc, "height"), 512);
  EXPECT_GT(List(sc, "objects").values_size(), 0);
  const cv::Mat closing_thumb = cv::imread(thumbnail.string());
  ASSERT_FALSE(closing_thumb.empty()) << "the thumbnail is not a readable JPEG";
  const fs::path earlier_thumbnail = dir_.path() / "earlier.jpg";
  ASSERT_EQ(Placerec({"scene", std::to_string(earlier), "--thumbnail", earlier_thumbnail.string()}).exit_code,
            0);
  const cv::Mat earlier_thumb = cv::imread(earlier_thumbnail.string());
  ASSERT_FALSE(earlier_thumb.empty());

  // show-loop: the two thumbnails side by side.
  const fs::path picture = dir_.path() / "loop.png";
  const CliResult shown = Placerec(
      {"show-loop", std::to_string(closing), std::to_string(earlier), "--out", picture.string(), "--json"});
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_TRUE(Flag(JsonObject(shown.out), "loop_found"));
  EXPECT_GT(Number(JsonObject(shown.out), "object_pairs"), 0);
  const cv::Mat drawn = cv::imread(picture.string());
  ASSERT_FALSE(drawn.empty());
  EXPECT_EQ(drawn.cols, closing_thumb.cols + earlier_thumb.cols);
  EXPECT_EQ(drawn.rows, std::max(closing_thumb.rows, earlier_thumb.rows));

  // show-loop of two scenes no loop joins: drawn unjoined, said so, exit 0.
  const long long first = submitted.scene_of_frame.at(0), second = submitted.scene_of_frame.at(1);
  const CliResult unjoined = Placerec({"show-loop", std::to_string(first), std::to_string(second), "--out",
                                       (dir_.path() / "no.png").string()});
  EXPECT_EQ(unjoined.exit_code, 0) << unjoined.err;
  EXPECT_NE(unjoined.err.find("no loop is stored between scenes"), std::string::npos) << unjoined.err;
  EXPECT_TRUE(fs::exists(dir_.path() / "no.png"));

  // query: the closing frame's photo ranks the scene it closed the loop on.
  std::string closing_photo;
  for (const auto& [frame, id] : submitted.scene_of_frame) {
    if (id == closing) closing_photo = path_of_index_.at(frame);
  }
  const CliResult query = Placerec({"query", closing_photo, "--json", "--max-results", "10"});
  ASSERT_EQ(query.exit_code, 0) << query.err;
  const Struct answer = JsonObject(query.out);
  std::vector<long long> ranked;
  for (const auto& candidate : List(answer, "candidates").values()) {
    ranked.push_back(static_cast<long long>(Number(candidate.struct_value(), "scene_id")));
  }
  EXPECT_NE(std::find(ranked.begin(), ranked.end(), earlier), ranked.end())
      << "scene " << earlier << " is not among the candidates for " << closing_photo;
  const CliResult after_query = Placerec({"stats", "--json"});
  ASSERT_EQ(after_query.exit_code, 0) << after_query.err;
  EXPECT_EQ(Number(JsonObject(after_query.out), "scenes"), 30) << "query must not store anything";
}

TEST_F(SubmitInspectTest, FollowListsFromAnIdWatchesLiveAndReconnectsAfterARestart) {
  const Submitted submitted = SubmitCastle();
  ASSERT_FALSE(HasFailure());
  ASSERT_GE(submitted.loops.size(), 2u);
  const long long from = std::get<0>(*submitted.loops.begin());
  std::set<LoopKey> expected(std::next(submitted.loops.begin()), submitted.loops.end());

  CliProcess follow("placerec", {"loops", "--follow", "--json", "--from-loop-id", std::to_string(from),
                                 "--server", server_.address()});
  ASSERT_TRUE(follow.WaitForLines(expected.size())) << follow.out() << follow.err();

  // The server restarts: the watch ends with UNAVAILABLE and the follower
  // reconnects from the last loop it printed.
  ASSERT_EQ(server_.Terminate(), 0) << server_.log();
  ASSERT_TRUE(StartServer()) << server_.log();

  // A second robot sees the courtyard again: another robot's scene needs no
  // time gap, so its frames close loops with r1's at once.
  const fs::path second = dir_.path() / "second.txt";
  {
    std::ofstream out(second);
    out << "0 " << *DataRoot() << "/strecha-768/castle-P30/images/0001.jpg r2 0\n"
        << "1 " << *DataRoot() << "/strecha-768/castle-P30/images/0002.jpg r2 10\n";
  }
  const CliResult more = Placerec({"submit", "--sequence", second.string(), "--json"});
  ASSERT_EQ(more.exit_code, 0) << more.err;
  const std::size_t before_r2 = expected.size();
  for (const Struct& line : JsonLines(more.out)) {
    for (const auto& loop : List(line, "loops").values()) {
      expected.insert({static_cast<long long>(Number(loop.struct_value(), "loop_id")),
                       static_cast<long long>(Number(line, "scene_id")),
                       static_cast<long long>(Number(loop.struct_value(), "scene_id"))});
    }
  }
  ASSERT_GT(expected.size(), before_r2) << "r2's frames closed no loop";

  ASSERT_TRUE(follow.WaitForLines(expected.size())) << follow.out() << follow.err();
  EXPECT_EQ(follow.Interrupt(), 0) << follow.err();
  EXPECT_NE(follow.err().find("UNAVAILABLE"), std::string::npos) << follow.err();
  EXPECT_NE(
      follow.err().find("reconnecting from loop " + std::to_string(std::get<0>(*submitted.loops.rbegin()))),
      std::string::npos)
      << follow.err();
  CliResult followed;
  followed.out = follow.out();
  EXPECT_EQ(JsonLines(followed.out).size(), expected.size()) << "a loop was printed twice";
  EXPECT_EQ(ListedLoops(followed), expected) << "a loop was missed";
}

}  // namespace
}  // namespace placerec::testing
