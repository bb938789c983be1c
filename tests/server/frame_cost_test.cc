// Issue 17's per-frame cost bound against a real server with the default
// options (2 workers, queue depth 8): the largest frames the limits accept
// (8192 px sides, 24 Mpx, solid colour and noise, made at test time), sent
// all at once, are answered, described within the analysis bound (1024 px
// side, 0.5 Mpx), and
// the server's peak resident memory stays under the 1.5 GB goal. Before
// the bound, four 8000x3000 frames took it to 9.2 GB.
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "tests/server/server_test_support.h"
#include "tests/test_frames.h"

namespace placerec::testing {
namespace {

constexpr std::size_t kPeakGoalKb = 1'500'000;  // 1.5 GB: issue 17's goal for 2 workers
constexpr int kAnalysisSide = 1024;             // PipelineOptions::max_analysis_side's default
constexpr int kAnalysisPixels = 524'288;        // and max_analysis_pixels' default

struct Answer {
  grpc::Status status;
  v1::SubmitImageResponse response;
};

// Every frame `copies` times at once, each copy from its own robot.
std::vector<Answer> SubmitAllAtOnce(v1::PlaceRecognition::Stub& stub, const std::vector<SyntheticFrame>& frames,
                                    int copies) {
  std::vector<Answer> answers(frames.size() * static_cast<std::size_t>(copies));
  std::vector<std::thread> robots;
  for (std::size_t i = 0; i < answers.size(); ++i) {
    robots.emplace_back([&, i] {
      v1::SubmitImageRequest request;
      request.set_robot_id("large-" + std::to_string(i));
      request.set_capture_time_us(1'000'000);
      const std::vector<std::uint8_t>& bytes = frames[i % frames.size()].bytes;
      request.set_image(std::string(bytes.begin(), bytes.end()));
      answers[i].status = stub.SubmitImage(ContextWithDeadline(120).get(), request, &answers[i].response);
    });
  }
  for (std::thread& t : robots) t.join();
  return answers;
}

TEST(FrameCost, MaxSizeFramesAreAnsweredWithinTheAnalysisBoundAndTheMemoryGoal) {
  const std::vector<SyntheticFrame> frames = MaxSizeFrames();
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "f.db").string()})) << server.log();
  auto stub = Connect(server.address());
  // Two copies: 8 frames, all admitted (2 workers + 8 queued), so both
  // workers hold a maximum-size frame at once.
  const std::vector<Answer> answers = SubmitAllAtOnce(*stub, frames, 2);
  for (std::size_t i = 0; i < answers.size(); ++i) {
    const SyntheticFrame& frame = frames[i % frames.size()];
    ASSERT_TRUE(answers[i].status.ok()) << frame.name << ": " << answers[i].status.error_message();
    v1::GetSceneRequest get;
    get.set_scene_id(answers[i].response.scene_id());
    v1::GetSceneResponse scene;
    ASSERT_TRUE(stub->GetScene(ContextWithDeadline(10).get(), get, &scene).ok());
    // The largest size within the bound: one of its two limits is reached.
    const int side = std::max(scene.width(), scene.height());
    const int pixels = scene.width() * scene.height();
    EXPECT_LE(side, kAnalysisSide) << frame.name;
    EXPECT_LE(pixels, kAnalysisPixels) << frame.name;
    EXPECT_TRUE(side == kAnalysisSide || pixels > kAnalysisPixels * 99 / 100) << frame.name << ": " << scene.width()
                                                                               << "x" << scene.height();
    const double declared = static_cast<double>(frame.size.width) / frame.size.height;
    EXPECT_NEAR(static_cast<double>(scene.width()) / scene.height(), declared, declared * 0.01) << frame.name;
  }
  const std::size_t peak_kb = ProcessMemoryKb(server.pid(), "VmHWM");
  EXPECT_GT(peak_kb, 0u);
  EXPECT_LT(peak_kb, kPeakGoalKb) << "the server's peak resident memory";
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

// A PNG or progressive JPEG above max_full_decode_pixels (8.4 Mpx) costs its
// full size to decode whatever the analysis size: refused before it is
// queued, with the limit named; a baseline JPEG of the same size is not.
TEST(FrameCost, FullCostFramesAboveTheirLimitAreRefusedAtTheDoor) {
  TempDir dir;
  ServerProcess server;
  ASSERT_TRUE(server.Start({"--db", (dir.path() / "f.db").string()})) << server.log();
  auto stub = Connect(server.address());
  const cv::Size size(3000, 2801);  // 8.403 Mpx
  const auto submit = [&](const SyntheticFrame& frame) {
    v1::SubmitImageRequest request;
    request.set_robot_id("large");
    request.set_capture_time_us(1'000'000);
    request.set_image(std::string(frame.bytes.begin(), frame.bytes.end()));
    v1::SubmitImageResponse response;
    return stub->SubmitImage(ContextWithDeadline(60).get(), request, &response);
  };
  for (const SyntheticFrame& frame :
       {MakeFrame(size, FrameContent::kSolid, ".png"), MakeFrame(size, FrameContent::kSolid, ".jpg", true)}) {
    const grpc::Status status = submit(frame);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << frame.name;
    EXPECT_NE(status.error_message().find("over the limit of 8400000 for a"), std::string::npos)
        << frame.name << ": " << status.error_message();
  }
  EXPECT_TRUE(submit(MakeFrame(size, FrameContent::kSolid, ".jpg")).ok()) << "baseline JPEG";
  v1::GetStatsResponse stats;
  ASSERT_TRUE(stub->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
  EXPECT_EQ(stats.scenes(), 1) << "nothing stored of the refused frames";
  EXPECT_EQ(stats.limits().max_full_decode_pixels(), 8'400'000);
  EXPECT_EQ(server.Terminate(), 0) << server.log();
}

}  // namespace
}  // namespace placerec::testing
