// Restart: half a sequence, the server stopped (SIGTERM, and separately
// SIGKILL), started again on the same database, the rest streamed: the loops
// that cross the restart are found and nothing acknowledged is missing.
#include <gtest/gtest.h>

#include <csignal>
#include <set>

#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

struct Acknowledged {
  std::set<std::int64_t> scenes;
  std::set<std::pair<int, std::int64_t>> loops;  // (query frame index, matched scene id)
};

void Record(const std::vector<v1::FrameResult>& results, Acknowledged& ack) {
  for (const v1::FrameResult& r : results) {
    ASSERT_TRUE(r.has_result()) << r.error().message();
    ack.scenes.insert(r.result().scene_id());
    for (const v1::LoopMatch& loop : r.result().loops()) ack.loops.insert({std::stoi(r.result().frame_id()), loop.scene_id()});
  }
}

void RunAcrossRestart(bool kill) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_EQ(frames.size(), 30u);
  const std::vector<SequenceFrame> first(frames.begin(), frames.begin() + 20);
  const std::vector<SequenceFrame> rest(frames.begin() + 20, frames.end());
  TempDir dir;
  const std::string db = (dir.path() / "restart.db").string();
  Acknowledged ack;
  {
    ServerProcess server;
    ASSERT_TRUE(server.Start({"--db", db})) << server.log();
    auto stub = Connect(server.address());
    Record(StreamRobot(*stub, first, std::chrono::steady_clock::now(), 0.0), ack);
    if (kill) {
      server.Kill();
    } else {
      EXPECT_EQ(server.Terminate(), 0) << server.log();
    }
  }
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", db})) << server.log();
  auto stub = Connect(server.address());
  for (const std::int64_t scene : ack.scenes) {
    v1::GetSceneRequest get;
    get.set_scene_id(scene);
    v1::GetSceneResponse answer;
    EXPECT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &answer).ok()) << "scene " << scene << " lost";
  }
  const std::size_t loops_before = ack.loops.size();
  Record(StreamRobot(*stub, rest, std::chrono::steady_clock::now(), 0.0), ack);
  EXPECT_EQ(ack.scenes.size(), frames.size());
  // Frames 25-29 close the loop on frames 0-9, stored before the restart.
  const std::int64_t last_before_restart = *std::next(ack.scenes.begin(), 19);
  int crossing = 0;
  for (const auto& [query, matched] : ack.loops) crossing += query >= 20 && matched <= last_before_restart;
  EXPECT_GT(ack.loops.size(), loops_before);
  EXPECT_GT(crossing, 0) << "no loop crossed the restart";
  v1::GetStatsResponse stats;
  ASSERT_TRUE(stub->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  EXPECT_EQ(stats.scenes(), static_cast<std::int64_t>(frames.size()));
  EXPECT_EQ(stats.loops(), static_cast<std::int64_t>(ack.loops.size()));
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

TEST(Restart, AfterSigtermTheLoopsAcrossItAreFound) { RunAcrossRestart(/*kill=*/false); }
TEST(Restart, AfterSigkillTheLoopsAcrossItAreFound) { RunAcrossRestart(/*kill=*/true); }

}  // namespace
}  // namespace placerec::testing
