// Nothing acknowledged is lost: two robots, one after the other, stream
// their frames while the server is killed with SIGKILL at random moments and restarted, 20 times.
// Each robot resends from its first unacknowledged frame after a restart
// (a frame stored before its answer was lost is answered ALREADY_EXISTS).
// At the end every frame is stored exactly once, every acknowledged scene is
// there, and the loops found equal those of a run without kills.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <iterator>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

constexpr int kKills = 20;

// The address of the server currently running, and whether the run is over.
class ServerAddress {
 public:
  void Set(std::string address) {
    std::lock_guard lock(mutex_);
    address_ = std::move(address);
  }
  std::string Get() const {
    std::lock_guard lock(mutex_);
    return address_;
  }

 private:
  mutable std::mutex mutex_;
  std::string address_;
};

using FrameKey = std::pair<std::string, std::int64_t>;  // robot, capture time (µs)

struct RobotRun {
  std::vector<SequenceFrame> frames;
  std::set<std::int64_t> acknowledged_scenes;
  int resends = 0;
  int already_stored = 0;
};

// Streams the robot's frames from the first unacknowledged one until all
// are acknowledged, reconnecting whenever the stream breaks.
// `answers` counts the frames answered, for the killer to pace itself by.
void StreamUntilAcknowledged(const ServerAddress& server, RobotRun& run, std::atomic<int>& answers) {
  std::size_t next = 0;
  while (next < run.frames.size()) {
    auto stub = Connect(server.Get());
    auto context = ContextWithDeadline(60);
    auto stream = stub->StreamFrames(context.get());
    std::atomic<std::size_t> acknowledged{next};
    std::thread reader([&] {
      v1::FrameResult result;
      while (stream->Read(&result)) {
        const bool stored = result.has_result();
        const bool already = result.has_error() && result.error().code() == static_cast<int>(grpc::StatusCode::ALREADY_EXISTS);
        if (!stored && !already) break;  // UNAVAILABLE while shutting down: resend later
        if (stored) run.acknowledged_scenes.insert(result.result().scene_id());
        run.already_stored += already;
        ++answers;
        acknowledged = next + static_cast<std::size_t>(result.sequence()) + 1;
      }
    });
    for (std::size_t i = next; i < run.frames.size(); ++i) {
      if (!stream->Write(FrameRequestOf(run.frames[i]))) break;
    }
    stream->WritesDone();
    reader.join();
    stream->Finish();
    if (acknowledged < run.frames.size()) {
      ++run.resends;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    next = acknowledged;
  }
}

// (query, matched) frames of every stored loop, frames named by (robot, capture time).
std::set<std::pair<FrameKey, FrameKey>> StoredLoops(v1::PlaceRecognition::Stub& stub) {
  std::map<std::int64_t, FrameKey> frame_of_scene;
  const auto frame_of = [&](std::int64_t scene) {
    if (const auto it = frame_of_scene.find(scene); it != frame_of_scene.end()) return it->second;
    v1::GetSceneRequest get;
    get.set_scene_id(scene);
    v1::GetSceneResponse answer;
    EXPECT_TRUE(stub.GetScene(ContextWithDeadline(10).get(), get, &answer).ok());
    return frame_of_scene[scene] = {answer.robot_id(), answer.capture_time_us()};
  };
  std::set<std::pair<FrameKey, FrameKey>> loops;
  v1::ListLoopsRequest list;
  list.set_page_size(1000);
  for (;;) {
    v1::ListLoopsResponse page;
    EXPECT_TRUE(stub.ListLoops(ContextWithDeadline(10).get(), list, &page).ok());
    for (const v1::LoopEvent& loop : page.loops()) {
      loops.insert({frame_of(loop.scene_id()), frame_of(loop.matched().scene_id())});
    }
    if (page.next_page_token().empty()) return loops;
    list.set_page_token(page.next_page_token());
  }
}

// The same frames run through core in one process, robot after robot.
std::set<std::pair<FrameKey, FrameKey>> LoopsWithoutKills(const std::vector<RobotRun>& runs) {
  Pipeline pipeline{PipelineOptions{}};
  PlaceDatabase database{PlaceDatabaseOptions{}};
  std::map<std::int64_t, FrameKey> frame_of_scene;
  std::set<std::pair<FrameKey, FrameKey>> loops;
  for (const RobotRun& run : runs) {
    for (const SequenceFrame& frame : run.frames) {
      const v1::SubmitImageRequest request = FrameRequestOf(frame);
      const std::vector<std::uint8_t> bytes(request.image().begin(), request.image().end());
      Result<SceneDescription> scene = pipeline.DescribeEncoded(bytes);
      if (!scene.ok()) continue;
      const double t = static_cast<double>(request.capture_time_us()) * 1e-6;
      Result<Decision> decision = database.Decide(*scene, frame.robot, t);
      if (!decision.ok()) continue;
      database.Apply(*decision);
      const FrameKey key{frame.robot.value, request.capture_time_us()};
      frame_of_scene[decision->scene.id.value] = key;
      for (const Loop& loop : decision->loops) loops.insert({key, frame_of_scene.at(loop.scene.value)});
    }
  }
  return loops;
}

TEST(Kill, TwentySigkillsWhileStreamingLoseNothingAcknowledged) {
  PLACEREC_REQUIRE_DATA();
  std::vector<RobotRun> runs(2);
  runs[0].frames = LoadSequence("strecha-768/castle-P30");
  runs[1].frames = LoadSequence("strecha-768/Herz-Jesus-P25");
  ASSERT_FALSE(runs[0].frames.empty());
  ASSERT_FALSE(runs[1].frames.empty());
  for (SequenceFrame& f : runs[1].frames) f.robot = RobotId{"herz"};
  const std::set<std::pair<FrameKey, FrameKey>> expected = LoopsWithoutKills(runs);
  ASSERT_FALSE(expected.empty());

  TempDir dir;
  const std::vector<std::string> args = {"--db", (dir.path() / "kill.db").string(), "--shutdown-grace", "1"};
  ServerAddress address;
  auto server = std::make_unique<ServerProcess>();
  ASSERT_TRUE(server->Start(args)) << server->log();
  address.Set(server->address());

  std::vector<std::thread> robots;
  std::atomic<int> finished{0};
  std::atomic<int> answers{0};
  // One robot after the other: with both at once the interleaving (which
  // differs from run to run, kills or not) changes which candidates step 5
  // compares, so there would be no single run without kills to compare with.
  robots.emplace_back([&] {
    for (RobotRun& run : runs) StreamUntilAcknowledged(address, run, answers);
    finished = static_cast<int>(runs.size());
  });
  // Each server lives until it has answered one frame, then for a random
  // time, but not past its second answer: so every kill lands at a random
  // moment of a frame's work, the run always advances, and 20 kills need at
  // most 40 of the 55 frames on a machine of any speed.
  std::mt19937 random(20261215);
  std::uniform_int_distribution<int> wait_ms(0, 400);
  const auto answers_reach = [&](int count, std::chrono::milliseconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (answers < count && finished < static_cast<int>(runs.size()) && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return answers >= count;
  };
  int kills = 0;
  while (kills < kKills && finished < static_cast<int>(runs.size())) {
    const int answered = answers;
    ASSERT_TRUE(answers_reach(answered + 1, std::chrono::seconds(60)) || finished == static_cast<int>(runs.size()))
        << "no frame answered within 60 s of a restart";
    answers_reach(answered + 2, std::chrono::milliseconds(wait_ms(random)));
    if (finished == static_cast<int>(runs.size())) break;
    server->Kill();
    ++kills;
    server = std::make_unique<ServerProcess>();
    ASSERT_TRUE(server->Start(args)) << server->log();
    address.Set(server->address());
  }
  for (std::thread& t : robots) t.join();
  EXPECT_EQ(kills, kKills) << "the robots finished before every kill: the run was too short";

  auto stub = Connect(server->address());
  v1::GetStatsResponse stats;
  ASSERT_TRUE(stub->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  EXPECT_EQ(stats.scenes(), static_cast<std::int64_t>(runs[0].frames.size() + runs[1].frames.size()))
      << "every frame stored exactly once";
  for (const RobotRun& run : runs) {
    for (const std::int64_t scene : run.acknowledged_scenes) {
      v1::GetSceneRequest get;
      get.set_scene_id(scene);
      v1::GetSceneResponse answer;
      EXPECT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &answer).ok()) << "acknowledged scene " << scene;
    }
  }
  const std::set<std::pair<FrameKey, FrameKey>> stored = StoredLoops(*stub);
  std::vector<std::pair<FrameKey, FrameKey>> missing, extra;
  std::set_difference(expected.begin(), expected.end(), stored.begin(), stored.end(), std::back_inserter(missing));
  std::set_difference(stored.begin(), stored.end(), expected.begin(), expected.end(), std::back_inserter(extra));
  EXPECT_TRUE(missing.empty() && extra.empty()) << missing.size() << " loops of the run without kills missing, "
                                                << extra.size() << " extra; first: "
                                                << (missing.empty() ? extra : missing).front().first.second << " -> "
                                                << (missing.empty() ? extra : missing).front().second.second;
  RecordProperty("kills", kills);
  RecordProperty("resends", runs[0].resends + runs[1].resends);
  RecordProperty("already_stored", runs[0].already_stored + runs[1].already_stored);
  std::printf("kills %d, resends %d, frames answered ALREADY_EXISTS %d\n", kills, runs[0].resends + runs[1].resends,
              runs[0].already_stored + runs[1].already_stored);
  EXPECT_EQ(server->Terminate(), 0) << server->log();
}

}  // namespace
}  // namespace placerec::testing
