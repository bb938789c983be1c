// Issue 17's per-robot caps on a real server: a robot over --max-robot-rate
// gets RESOURCE_EXHAUSTED at once, on SubmitImage and on each frame of a
// stream, and another robot is served meanwhile.
#include <gtest/gtest.h>

#include "tests/server/server_test_support.h"
#include "tests/test_frames.h"

namespace placerec::testing {
namespace {

v1::SubmitImageRequest Request(const std::string& robot, std::int64_t capture_time_us) {
  static const std::vector<std::uint8_t> bytes = MakeFrame({640, 480}, FrameContent::kNoise, ".jpg").bytes;
  v1::SubmitImageRequest request;
  request.set_robot_id(robot);
  request.set_capture_time_us(capture_time_us);
  request.set_image(std::string(bytes.begin(), bytes.end()));
  return request;
}

class RobotCaps : public ::testing::Test {
 protected:
  void SetUp() override {
    // A burst of one frame, then one every 1000 s: the second is over the rate.
    ASSERT_TRUE(server_.Start({"--db", (dir_.path() / "caps.db").string(), "--max-robot-rate", "0.001"}))
        << server_.log();
    stub_ = Connect(server_.address());
  }
  grpc::Status Submit(const std::string& robot, std::int64_t capture_time_us) {
    v1::SubmitImageResponse response;
    return stub_->SubmitImage(ContextWithDeadline(60).get(), Request(robot, capture_time_us), &response);
  }

  TempDir dir_;
  ServerProcess server_;
  std::unique_ptr<v1::PlaceRecognition::Stub> stub_;
};

TEST_F(RobotCaps, SubmitImageOverTheRateIsRefusedAndAnotherRobotServed) {
  ASSERT_TRUE(Submit("fast", 1'000'000).ok());
  const grpc::Status over = Submit("fast", 2'000'000);
  EXPECT_EQ(over.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(over.error_message().find("over its rate"), std::string::npos) << over.error_message();
  EXPECT_TRUE(Submit("slow", 1'000'000).ok());
  EXPECT_EQ(server_.Terminate(), 0) << server_.log();
}

TEST_F(RobotCaps, AStreamedFrameOverTheRateIsRefusedAloneAndTheStreamGoesOn) {
  auto context = ContextWithDeadline(60);
  auto stream = stub_->StreamFrames(context.get());
  ASSERT_TRUE(stream->Write(Request("streamer", 1'000'000)));
  v1::FrameResult first;
  ASSERT_TRUE(stream->Read(&first));
  EXPECT_TRUE(first.has_result()) << first.error().message();
  ASSERT_TRUE(stream->Write(Request("streamer", 2'000'000)));
  v1::FrameResult second;
  ASSERT_TRUE(stream->Read(&second));
  ASSERT_TRUE(second.has_error());
  EXPECT_EQ(second.error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(server_.Terminate(), 0) << server_.log();
}

}  // namespace
}  // namespace placerec::testing
