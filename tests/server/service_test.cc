// The service end to end: a real placerec-server on 127.0.0.1 with a real
// database file, fed the shared sequences over gRPC, against the same
// frames run offline through core.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

v1::GetStatsResponse Stats(v1::PlaceRecognition::Stub& stub) {
  v1::GetStatsResponse stats;
  const grpc::Status status = stub.GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return stats;
}

TEST(Service, FleetStreamedByTwoRobotsAtOnceFindsTheOfflineLoops) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/fleet");
  ASSERT_FALSE(frames.empty());
  const std::set<IndexPair> offline = OfflineLoops(frames);

  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "fleet.db").string()})) << server.log();
  auto stub = Connect(server.address());
  const StreamedLoops online = StreamSequence(*stub, frames);
  ASSERT_EQ(online.index_of_scene.size(), frames.size());
  EXPECT_EQ(online.loops, offline);
  int cross_robot = 0;
  for (const auto& [q, m] : online.loops) cross_robot += frames[static_cast<std::size_t>(q)].robot != frames[static_cast<std::size_t>(m)].robot;
  EXPECT_GT(cross_robot, 0) << "no loop between the two robots on the facade";

  const v1::GetStatsResponse stats = Stats(*stub);
  EXPECT_EQ(stats.scenes(), static_cast<std::int64_t>(frames.size()));
  EXPECT_EQ(stats.robots(), 2);
  EXPECT_EQ(stats.loops(), online.loop_answers);

  // ListLoops in pages of 3 gives every loop once, ascending.
  std::vector<v1::LoopEvent> listed;
  v1::ListLoopsRequest list;
  list.set_page_size(3);
  for (;;) {
    v1::ListLoopsResponse page;
    ASSERT_TRUE(stub->ListLoops(ContextWithDeadline(10).get(), list, &page).ok());
    listed.insert(listed.end(), page.loops().begin(), page.loops().end());
    if (page.next_page_token().empty()) break;
    list.set_page_token(page.next_page_token());
  }
  ASSERT_EQ(listed.size(), static_cast<std::size_t>(online.loop_answers));
  for (std::size_t i = 1; i < listed.size(); ++i) EXPECT_LT(listed[i - 1].loop_id(), listed[i].loop_id());

  // A scene of a loop: its objects and thumbnail.
  v1::GetSceneRequest get;
  get.set_scene_id(listed.front().matched().scene_id());
  get.set_include_thumbnail(true);
  v1::GetSceneResponse scene;
  ASSERT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &scene).ok());
  EXPECT_EQ(scene.width(), 768);
  EXPECT_FALSE(scene.objects().empty());
  EXPECT_GT(scene.thumbnail_jpeg().size(), 1000u);
  EXPECT_EQ(static_cast<unsigned char>(scene.thumbnail_jpeg()[0]), 0xFF);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

// QueryPlace ranks a revisited place and stores nothing.
TEST(Service, QueryPlaceRanksTheKnownPlaceAndStoresNothing) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_GE(frames.size(), 30u);
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "q.db").string()})) << server.log();
  auto stub = Connect(server.address());
  const std::vector<SequenceFrame> first(frames.begin(), frames.begin() + 10);
  const std::vector<v1::FrameResult> results = StreamRobot(*stub, first, std::chrono::steady_clock::now(), 0.0);
  ASSERT_EQ(results.size(), first.size());
  const v1::GetStatsResponse before = Stats(*stub);

  v1::QueryPlaceRequest query;
  query.set_image(FrameRequestOf(frames[28]).image());  // the loop's end: frames 25-29 revisit 0-9
  query.set_max_results(5);
  v1::QueryPlaceResponse answer;
  const grpc::Status status = stub->QueryPlace(ContextWithDeadline(30).get(), query, &answer);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_FALSE(answer.candidates().empty());
  EXPECT_LE(answer.candidates_size(), 5);
  for (int i = 1; i < answer.candidates_size(); ++i) {
    EXPECT_GE(answer.candidates(i - 1).score(), answer.candidates(i).score());
  }
  const v1::GetStatsResponse after = Stats(*stub);
  EXPECT_EQ(after.scenes(), before.scenes());
  EXPECT_EQ(after.loops(), before.loops());
  EXPECT_EQ(server.Terminate(), 0);
}

// WatchLoops from now sees every loop found while it watches; from a loop
// id it replays the stored ones after it first.
TEST(Service, WatchLoopsSeesEveryLoopLiveAndReplaysFromAnId) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "w.db").string()})) << server.log();
  auto stub = Connect(server.address());

  auto watch_context = ContextWithDeadline(120);
  v1::WatchLoopsRequest watch;
  auto reader = stub->WatchLoops(watch_context.get(), watch);
  std::mutex watched_mutex;
  std::vector<std::int64_t> watched;  // guarded by watched_mutex
  std::thread watcher([&] {
    v1::LoopEvent event;
    while (reader->Read(&event)) {
      std::lock_guard lock(watched_mutex);
      watched.push_back(event.loop_id());
    }
  });
  const auto watched_count = [&] {
    std::lock_guard lock(watched_mutex);
    return watched.size();
  };
  const std::vector<v1::FrameResult> results = StreamRobot(*stub, frames, std::chrono::steady_clock::now(), 0.0);
  std::vector<std::int64_t> reported;
  for (const v1::FrameResult& r : results) {
    for (const v1::LoopMatch& loop : r.result().loops()) reported.push_back(loop.loop_id());
  }
  ASSERT_FALSE(reported.empty()) << "castle-P30 closes its loop";
  // The answers come after the loops are published: wait for the watcher to catch up.
  for (int i = 0; i < 100 && watched_count() < reported.size(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  watch_context->TryCancel();
  watcher.join();
  std::sort(watched.begin(), watched.end());
  std::sort(reported.begin(), reported.end());
  EXPECT_EQ(watched, reported);

  // Replay: every stored loop after the first.
  auto replay_context = ContextWithDeadline(10);
  watch.set_from_loop_id(reported.front());
  auto replay = stub->WatchLoops(replay_context.get(), watch);
  std::vector<std::int64_t> replayed;
  v1::LoopEvent event;
  while (replayed.size() + 1 < reported.size() && replay->Read(&event)) replayed.push_back(event.loop_id());
  replay_context->TryCancel();
  EXPECT_EQ(replayed, std::vector<std::int64_t>(reported.begin() + 1, reported.end()));
  EXPECT_EQ(server.Terminate(), 0);
}

}  // namespace
}  // namespace placerec::testing
