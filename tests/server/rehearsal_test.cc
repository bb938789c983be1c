// Rehearsal through the real server (core/places/place_database.h,
// RehearsalOptions): a robot that sends the same photo 100 times, a second
// apart, leaves one stored scene; every answer after the first says it was
// rehearsed into that scene, none reports a loop onto it, and after a
// SIGKILL and restart a resend of one of those frames is recognised.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

constexpr int kFrames = 100;

v1::GetStatsResponse Stats(v1::PlaceRecognition::Stub& stub) {
  v1::GetStatsResponse stats;
  EXPECT_TRUE(stub.GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  return stats;
}

TEST(Rehearsal, OnePhotoSentAHundredTimesLeavesOneScene) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> castle = LoadSequence("strecha-768/castle-P30");
  ASSERT_FALSE(castle.empty());
  std::vector<SequenceFrame> still;
  for (int i = 0; i < kFrames; ++i) {
    SequenceFrame frame = castle.front();
    frame.index = i;
    frame.time = 1000.0 + i;  // a second apart: the last ones are past the 60 s loop gap
    still.push_back(frame);
  }
  TempDir dir;
  const std::string db = (dir.path() / "rehearsal.db").string();
  std::int64_t scene = 0;
  {
    ServerProcess server;
    ASSERT_TRUE(server.Start({"--db", db})) << server.log();
    auto stub = Connect(server.address());
    const std::vector<v1::FrameResult> results = StreamRobot(*stub, still, std::chrono::steady_clock::now(), 0.0);
    ASSERT_EQ(results.size(), still.size());
    ASSERT_TRUE(results[0].has_result()) << results[0].error().message();
    EXPECT_FALSE(results[0].result().rehearsed());
    scene = results[0].result().scene_id();
    for (std::size_t i = 1; i < results.size(); ++i) {
      ASSERT_TRUE(results[i].has_result()) << i << ": " << results[i].error().message();
      const v1::SubmitImageResponse& r = results[i].result();
      EXPECT_TRUE(r.rehearsed()) << "frame " << i << " stored as scene " << r.scene_id();
      EXPECT_EQ(r.scene_id(), scene) << "frame " << i;
      EXPECT_TRUE(r.new_place()) << "frame " << i << " closed a loop onto the scene it stayed at";
    }
    const v1::GetStatsResponse stats = Stats(*stub);
    EXPECT_EQ(stats.scenes(), 1);
    EXPECT_EQ(stats.rehearsed_frames(), kFrames - 1);
    EXPECT_EQ(stats.loops(), 0);
    server.Kill();
  }
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", db})) << server.log();
  auto stub = Connect(server.address());
  const v1::GetStatsResponse stats = Stats(*stub);
  EXPECT_EQ(stats.scenes(), 1);
  EXPECT_EQ(stats.rehearsed_frames(), kFrames - 1);
  v1::GetSceneRequest get;
  get.set_scene_id(scene);
  v1::GetSceneResponse stored;
  ASSERT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &stored).ok());
  EXPECT_EQ(stored.weight(), kFrames);
  EXPECT_EQ(stored.last_seen_us(), static_cast<std::int64_t>((1000.0 + kFrames - 1) * 1e6));
  v1::SubmitImageResponse answer;
  const grpc::Status resend = stub->SubmitImage(ContextWithDeadline(60).get(), FrameRequestOf(still[50]), &answer);
  EXPECT_EQ(resend.error_code(), grpc::StatusCode::ALREADY_EXISTS) << resend.error_message();
  EXPECT_NE(resend.error_message().find("scene " + std::to_string(scene)), std::string::npos) << resend.error_message();
  EXPECT_EQ(Stats(*stub).rehearsed_frames(), kFrames - 1) << "a resend changed the count";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

}  // namespace
}  // namespace placerec::testing
