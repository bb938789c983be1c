// Retention and forgetting through the real server (issue: a service that
// runs for months): --max-scenes holds the stored scenes and GetStats and
// /metrics say so; a SIGKILL among the evictions loses no acknowledged frame
// and leaves no loop pointing at a missing scene; an operator forgets a
// robot's scenes and a capture time range, durably, and a robot's token
// may not (the role table itself is security_test's).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/server_test_support.h"
#include "tests/server/web_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

constexpr char kOperatorToken[] = "operator-token-retention-0001";
constexpr char kRobotToken[] = "alpha-robot-token-retention-01";

v1::GetStatsResponse Stats(v1::PlaceRecognition::Stub& stub, const std::string& token = "") {
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(30);
  if (!token.empty()) context->AddMetadata("authorization", std::string("Bearer ") + token);
  v1::GetStatsResponse stats;
  const grpc::Status status = stub.GetStats(context.get(), v1::GetStatsRequest(), &stats);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return stats;
}

grpc::Status Forget(v1::PlaceRecognition::Stub& stub, const std::string& token, const v1::ForgetScenesRequest& request,
                    v1::ForgetScenesResponse* response) {
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(60);
  if (!token.empty()) context->AddMetadata("authorization", std::string("Bearer ") + token);
  return stub.ForgetScenes(context.get(), request, response);
}

// Every listed loop's two scenes are stored.
void ExpectNoDanglingLoop(v1::PlaceRecognition::Stub& stub, const std::string& token = "") {
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(30);
  if (!token.empty()) context->AddMetadata("authorization", std::string("Bearer ") + token);
  v1::ListLoopsRequest request;
  request.set_page_size(1000);
  v1::ListLoopsResponse loops;
  ASSERT_TRUE(stub.ListLoops(context.get(), request, &loops).ok());
  for (const v1::LoopEvent& loop : loops.loops()) {
    for (const std::int64_t scene : {loop.scene_id(), loop.matched().scene_id()}) {
      std::unique_ptr<grpc::ClientContext> get_context = ContextWithDeadline(30);
      if (!token.empty()) get_context->AddMetadata("authorization", std::string("Bearer ") + token);
      v1::GetSceneRequest get;
      get.set_scene_id(scene);
      v1::GetSceneResponse found;
      EXPECT_TRUE(stub.GetScene(get_context.get(), get, &found).ok()) << "loop " << loop.loop_id() << " scene " << scene;
    }
  }
}

int MetricsPort(const std::string& log) {
  std::smatch m;
  return std::regex_search(log, m, std::regex("metrics on port ([0-9]+)")) ? std::stoi(m[1]) : 0;
}

TEST(Retention, TheServerHoldsMaxScenesAndSaysSo) {
  PLACEREC_REQUIRE_DATA();
  std::vector<SequenceFrame> tour = LoadSequence("strecha-768/tour");
  ASSERT_GE(tour.size(), 30u);
  tour.resize(30);
  TempDir dir;
  const std::string db = (dir.path() / "retention.db").string();
  const std::vector<std::string> args = {"--db", db, "--max-scenes", "8", "--retention-slack", "0",
                                         "--loop-protection", "0"};
  std::int64_t scenes = 0;
  {
    ServerProcess server;
    ASSERT_TRUE(server.Start(args)) << server.log();
    auto stub = Connect(server.address());
    const std::vector<v1::FrameResult> results = StreamRobot(*stub, tour, std::chrono::steady_clock::now(), 0.0);
    ASSERT_EQ(results.size(), tour.size());
    int stored = 0;
    for (const v1::FrameResult& r : results) {
      ASSERT_TRUE(r.has_result()) << r.error().message();
      stored += !r.result().rehearsed();
    }
    const v1::GetStatsResponse stats = Stats(*stub);
    scenes = stats.scenes();
    EXPECT_EQ(scenes, 8);
    EXPECT_EQ(stats.retention().max_scenes(), 8);
    EXPECT_EQ(stats.retention().max_index_bytes(), 0);
    EXPECT_EQ(stats.retention().evicted_scenes(), stored - 8);
    EXPECT_EQ(stats.retention().evictions(), stored - 8);  // slack 0: one scene a batch
    EXPECT_GT(stats.retention().descriptor_free_bytes(), 0);
    ExpectNoDanglingLoop(*stub);
    const int port = MetricsPort(server.log());
    ASSERT_GT(port, 0);
    const std::string metrics = RawHttpExchange(port, "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
    EXPECT_NE(metrics.find("placerec_retention{kind=\"max_scenes\",map=\"default\"} 8"), std::string::npos) << metrics.substr(0, 3000);
    EXPECT_NE(metrics.find("placerec_retention{kind=\"evicted_scenes\",map=\"default\"} " + std::to_string(stored - 8)),
              std::string::npos);
    EXPECT_EQ(server.Terminate(), 0) << server.log();
  }
  ServerProcess server;
  ASSERT_TRUE(server.Start(args)) << server.log();
  auto stub = Connect(server.address());
  EXPECT_EQ(Stats(*stub).scenes(), scenes) << "the evictions are durable";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

// The server is killed while tour streams in and a scene is evicted every
// frame; after the restart the robot's newest answered frames (which
// retention never evicts) are stored, and every loop's scenes are there.
TEST(Retention, SigkillAmongEvictionsLosesNoAcknowledgedFrame) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> tour = LoadSequence("strecha-768/tour");
  ASSERT_GE(tour.size(), 40u);
  TempDir dir;
  const std::string db = (dir.path() / "kill.db").string();
  const std::vector<std::string> args = {"--db", db, "--max-scenes", "6", "--retention-slack", "0",
                                         "--loop-protection", "0"};
  std::vector<v1::SubmitImageResponse> results;  // the answers before the kill, in tour's order
  {
    ServerProcess server;
    ASSERT_TRUE(server.Start(args)) << server.log();
    auto stub = Connect(server.address());
    std::thread robot([&] {
      for (const SequenceFrame& frame : tour) {
        v1::SubmitImageResponse answer;
        if (!stub->SubmitImage(ContextWithDeadline(60).get(), FrameRequestOf(frame), &answer).ok()) return;
        results.push_back(answer);
      }
    });
    // Kill once a dozen frames are answered: evictions run with every frame from the seventh on.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      if (Stats(*stub).retention().evictions() >= 6) break;
    }
    server.Kill();
    robot.join();
  }
  ASSERT_GE(results.size(), 10u);
  ASSERT_LT(results.size(), tour.size()) << "the kill came after the last frame";

  ServerProcess server;
  ASSERT_TRUE(server.Start(args)) << server.log();  // the rebuild found nothing dangling
  auto stub = Connect(server.address());
  EXPECT_LE(Stats(*stub).scenes(), 7);  // 6, or one more committed before its eviction
  // The newest answered frames that were stored, not rehearsed: still there (a resend is recognised).
  int checked = 0;
  for (std::size_t i = results.size(); i-- > 0 && checked < 4;) {
    if (results[i].rehearsed()) continue;
    v1::SubmitImageResponse answer;
    const grpc::Status resend = stub->SubmitImage(ContextWithDeadline(60).get(), FrameRequestOf(tour[i]), &answer);
    EXPECT_EQ(resend.error_code(), grpc::StatusCode::ALREADY_EXISTS) << "frame " << i << ": " << resend.error_message();
    ++checked;
  }
  EXPECT_EQ(checked, 4);
  ExpectNoDanglingLoop(*stub);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

std::filesystem::path WriteTokens(const std::filesystem::path& dir) {
  const std::filesystem::path tokens = dir / "tokens";
  std::ofstream(tokens) << kRobotToken << " alpha robot\n" << kOperatorToken << " ops operator\n";
  std::filesystem::permissions(tokens, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  return tokens;
}

TEST(Forget, AnOperatorForgetsARobotAndATimeRangeDurably) {
  PLACEREC_REQUIRE_DATA();
  std::vector<SequenceFrame> fleet = LoadSequence("strecha-768/fleet");
  ASSERT_GE(fleet.size(), 28u);
  fleet.resize(28);  // alpha's facade 0-13, bravo's castle 0-13
  std::vector<SequenceFrame> alpha, bravo;
  for (const SequenceFrame& f : fleet) (f.robot.value == "alpha" ? alpha : bravo).push_back(f);
  TempDir dir;
  const std::string db = (dir.path() / "forget.db").string();
  {
    ServerProcess server;
    ASSERT_TRUE(server.Start({"--db", db})) << server.log();
    auto stub = Connect(server.address());
    for (const auto* frames : {&alpha, &bravo}) {
      const std::vector<v1::FrameResult> results = StreamRobot(*stub, *frames, std::chrono::steady_clock::now(), 0.0);
      ASSERT_EQ(results.size(), frames->size());
    }
    EXPECT_EQ(server.Terminate(), 0) << server.log();
  }
  const std::vector<std::string> args = {"--db", db, "--tokens", WriteTokens(dir.path()).string()};
  ServerProcess server;
  ASSERT_TRUE(server.Start(args)) << server.log();
  auto stub = Connect(server.address());
  const v1::GetStatsResponse before = Stats(*stub, kOperatorToken);
  ASSERT_EQ(before.scenes(), 28);  // fleet's frames are 10 s apart: none rehearsed

  v1::ForgetScenesRequest alpha_request;
  alpha_request.set_robot_id("alpha");
  v1::ForgetScenesResponse response;
  EXPECT_EQ(Forget(*stub, "", alpha_request, &response).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(Forget(*stub, kRobotToken, alpha_request, &response).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(Forget(*stub, kOperatorToken, v1::ForgetScenesRequest(), &response).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::ForgetScenesRequest empty_range;
  empty_range.set_from_capture_time_us(50'000'000);
  empty_range.set_until_capture_time_us(50'000'000);
  EXPECT_EQ(Forget(*stub, kOperatorToken, empty_range, &response).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Stats(*stub, kOperatorToken).scenes(), before.scenes()) << "a refused forget deleted something";

  ASSERT_TRUE(Forget(*stub, kOperatorToken, alpha_request, &response).ok());
  EXPECT_EQ(response.scenes(), 14);
  EXPECT_GT(response.descriptor_bytes(), 0);
  const v1::GetStatsResponse after_alpha = Stats(*stub, kOperatorToken);
  EXPECT_EQ(after_alpha.scenes(), before.scenes() - response.scenes());
  EXPECT_EQ(after_alpha.robots(), 1);
  EXPECT_EQ(after_alpha.retention().forgotten_scenes(), response.scenes());

  // bravo's frames captured in [35 s, 75 s): those at 35, 45, 55, 65.
  v1::ForgetScenesRequest range;
  range.set_from_capture_time_us(35'000'000);
  range.set_until_capture_time_us(75'000'000);
  v1::ForgetScenesResponse range_response;
  ASSERT_TRUE(Forget(*stub, kOperatorToken, range, &range_response).ok());
  EXPECT_EQ(range_response.scenes(), 4);
  ExpectNoDanglingLoop(*stub, kOperatorToken);
  const std::int64_t left = Stats(*stub, kOperatorToken).scenes();
  EXPECT_EQ(server.Terminate(), 0) << server.log();

  ServerProcess restarted;
  ASSERT_TRUE(restarted.Start(args)) << restarted.log();
  auto again = Connect(restarted.address());
  EXPECT_EQ(Stats(*again, kOperatorToken).scenes(), left) << "the forgets are durable";
  EXPECT_EQ(Stats(*again, kOperatorToken).robots(), 1);
  EXPECT_EQ(restarted.Terminate(), 0) << restarted.log();
}

}  // namespace
}  // namespace placerec::testing
