// Bad input: malformed requests of every RPC, each answered with the right
// status code and a message, the server serving on and its database
// unchanged.
#include <gtest/gtest.h>

#include <functional>

#include <opencv2/imgcodecs.hpp>

#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

using Code = grpc::StatusCode;

std::string PngOf(int width, int height) {
  std::vector<std::uint8_t> png;
  cv::imencode(".png", cv::Mat(height, width, CV_8UC3, cv::Scalar(30, 90, 200)), png);
  return std::string(png.begin(), png.end());
}

// A real JPEG whose SOF declares other dimensions.
std::string WithDeclaredSize(std::string jpeg, int width, int height) {
  for (std::size_t i = 2; i + 9 < jpeg.size(); ++i) {
    const auto marker = static_cast<unsigned char>(jpeg[i + 1]);
    if (static_cast<unsigned char>(jpeg[i]) == 0xFF && (marker == 0xC0 || marker == 0xC1 || marker == 0xC2)) {
      jpeg[i + 5] = static_cast<char>(height >> 8);
      jpeg[i + 6] = static_cast<char>(height & 0xFF);
      jpeg[i + 7] = static_cast<char>(width >> 8);
      jpeg[i + 8] = static_cast<char>(width & 0xFF);
      return jpeg;
    }
  }
  ADD_FAILURE() << "no SOF marker";
  return jpeg;
}

// PNG signature and an IHDR chunk declaring width x height.
std::string PngHeaderDeclaring(std::uint32_t width, std::uint32_t height) {
  std::string png = PngOf(32, 32);
  for (int b = 0; b < 4; ++b) {
    png[16 + b] = static_cast<char>((width >> (24 - 8 * b)) & 0xFF);
    png[20 + b] = static_cast<char>((height >> (24 - 8 * b)) & 0xFF);
  }
  return png;
}

struct Case {
  std::string name;
  Code expected;
  std::function<grpc::Status(v1::PlaceRecognition::Stub&)> call;
};

grpc::Status Submit(v1::PlaceRecognition::Stub& stub, const v1::SubmitImageRequest& request) {
  v1::SubmitImageResponse response;
  return stub.SubmitImage(ContextWithDeadline(30).get(), request, &response);
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    PLACEREC_REQUIRE_DATA();
    const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
    ASSERT_FALSE(frames.empty());
    good_ = FrameRequestOf(frames[0]);
    good_.set_robot_id("r1");
    good_.set_capture_time_us(1'000'000'000);
    ASSERT_TRUE(server_.Start({"--db", (dir_.path() / "bad.db").string(), "--max-image-bytes", "1000000",
                               "--max-message-bytes", "2000000", "--max-image-side", "4096"}))
        << server_.log();
    stub_ = Connect(server_.address());
  }

  // A copy of the good request with one change.
  v1::SubmitImageRequest Good(const std::function<void(v1::SubmitImageRequest&)>& change) const {
    v1::SubmitImageRequest r = good_;
    change(r);
    return r;
  }

  v1::GetStatsResponse Stats() {
    v1::GetStatsResponse stats;
    EXPECT_TRUE(stub_->GetStats(ContextWithDeadline(10).get(), v1::GetStatsRequest(), &stats).ok());
    return stats;
  }

  std::vector<Case> SubmitCases() const;
  std::vector<Case> OtherCases() const;

  TempDir dir_;
  ServerProcess server_;
  std::unique_ptr<v1::PlaceRecognition::Stub> stub_;
  v1::SubmitImageRequest good_;
};

std::vector<Case> BadInput::SubmitCases() const {
  const auto submit = [](v1::SubmitImageRequest r) {
    return [r](v1::PlaceRecognition::Stub& s) { return Submit(s, r); };
  };
  const std::string jpeg = good_.image();
  const auto now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                          std::chrono::system_clock::now().time_since_epoch()).count();
  return {
      {"empty request", Code::INVALID_ARGUMENT, submit(v1::SubmitImageRequest())},
      {"no robot id", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.clear_robot_id(); }))},
      {"robot id of 65 characters", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_robot_id(std::string(65, 'a')); }))},
      {"robot id with a space", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_robot_id("robot one"); }))},
      {"robot id with a slash", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_robot_id("../etc"); }))},
      {"robot id with non-ASCII bytes", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_robot_id("r\xc3\xa9"); }))},
      {"no capture time", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.clear_capture_time_us(); }))},
      {"negative capture time", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_capture_time_us(-5); }))},
      {"capture time ten days ahead", Code::INVALID_ARGUMENT,
       submit(Good([&](auto& r) { r.set_capture_time_us(now_us + 10LL * 86400 * 1'000'000); }))},
      {"capture time at int64 max", Code::INVALID_ARGUMENT,
       submit(Good([](auto& r) { r.set_capture_time_us(std::numeric_limits<std::int64_t>::max()); }))},
      {"frame id of 200 bytes", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_frame_id(std::string(200, 'f')); }))},
      {"no image", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.clear_image(); }))},
      {"text instead of an image", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_image("hello, server"); }))},
      {"truncated JPEG", Code::INVALID_ARGUMENT, submit(Good([&](auto& r) { r.set_image(jpeg.substr(0, jpeg.size() / 3)); }))},
      {"JPEG cut inside its header", Code::INVALID_ARGUMENT, submit(Good([&](auto& r) { r.set_image(jpeg.substr(0, 40)); }))},
      {"PNG cut after its header", Code::INVALID_ARGUMENT,
       submit(Good([](auto& r) { r.set_image(PngOf(64, 64).substr(0, 60)); }))},
      {"JPEG magic then garbage", Code::INVALID_ARGUMENT,
       submit(Good([](auto& r) { r.set_image(std::string("\xFF\xD8\xFF", 3) + std::string(500, '\x7f')); }))},
      {"GIF", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_image("GIF89a" + std::string(100, '\0')); }))},
      {"BMP", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_image("BM" + std::string(100, '\0')); }))},
      {"TIFF", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_image(std::string("II*\0", 4) + std::string(100, '\0')); }))},
      {"WebP", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_image("RIFF\x10\0\0\0WEBPVP8 " + std::string(100, '\0')); }))},
      {"PNG declaring 100000x100000", Code::INVALID_ARGUMENT,
       submit(Good([](auto& r) { r.set_image(PngHeaderDeclaring(100000, 100000)); }))},
      {"JPEG declaring 60000x60000", Code::INVALID_ARGUMENT,
       submit(Good([&](auto& r) { r.set_image(WithDeclaredSize(jpeg, 60000, 60000)); }))},
      {"JPEG declaring 5000x100 (over the side limit)", Code::INVALID_ARGUMENT,
       submit(Good([&](auto& r) { r.set_image(WithDeclaredSize(jpeg, 5000, 100)); }))},
      {"1x1 PNG", Code::INVALID_ARGUMENT, submit(Good([](auto& r) { r.set_image(PngOf(1, 1)); }))},
      {"image over the byte limit", Code::INVALID_ARGUMENT,
       submit(Good([&](auto& r) { r.set_image(jpeg + std::string(1'200'000 - jpeg.size(), '\0')); }))},
      {"message over the size limit", Code::RESOURCE_EXHAUSTED,
       submit(Good([](auto& r) { r.set_image(std::string(3'000'000, '\xFF')); }))},
  };
}

std::vector<Case> BadInput::OtherCases() const {
  const std::string jpeg = good_.image();
  const auto query = [](int max_results, std::string image) {
    return [=](v1::PlaceRecognition::Stub& s) {
      v1::QueryPlaceRequest r;
      r.set_max_results(max_results);
      r.set_image(image);
      v1::QueryPlaceResponse response;
      return s.QueryPlace(ContextWithDeadline(30).get(), r, &response);
    };
  };
  const auto list = [](const std::function<void(v1::ListLoopsRequest&)>& change) {
    return [=](v1::PlaceRecognition::Stub& s) {
      v1::ListLoopsRequest r;
      change(r);
      v1::ListLoopsResponse response;
      return s.ListLoops(ContextWithDeadline(10).get(), r, &response);
    };
  };
  const auto scene = [](std::int64_t id) {
    return [=](v1::PlaceRecognition::Stub& s) {
      v1::GetSceneRequest r;
      r.set_scene_id(id);
      v1::GetSceneResponse response;
      return s.GetScene(ContextWithDeadline(10).get(), r, &response);
    };
  };
  return {
      {"query without an image", Code::INVALID_ARGUMENT, query(5, "")},
      {"query with text", Code::INVALID_ARGUMENT, query(5, "not an image")},
      {"query with max_results -1", Code::INVALID_ARGUMENT, query(-1, jpeg)},
      {"query with max_results 1000", Code::INVALID_ARGUMENT, query(1000, jpeg)},
      {"list with a forged page token", Code::INVALID_ARGUMENT, list([](auto& r) { r.set_page_token("abc"); })},
      {"list with a negative page token", Code::INVALID_ARGUMENT, list([](auto& r) { r.set_page_token("-4"); })},
      {"list with page size 5000", Code::INVALID_ARGUMENT, list([](auto& r) { r.set_page_size(5000); })},
      {"list until before since", Code::INVALID_ARGUMENT, list([](auto& r) { r.set_since_us(2000); r.set_until_us(1000); })},
      {"list with a bad robot id", Code::INVALID_ARGUMENT, list([](auto& r) { r.set_robot_id("a b"); })},
      {"scene 0", Code::INVALID_ARGUMENT, scene(0)},
      {"scene -5", Code::INVALID_ARGUMENT, scene(-5)},
      {"unknown scene", Code::NOT_FOUND, scene(987654321)},
      {"watch from a negative loop id", Code::INVALID_ARGUMENT,
       [](v1::PlaceRecognition::Stub& s) {
         v1::WatchLoopsRequest r;
         r.set_from_loop_id(-1);
         auto context = ContextWithDeadline(10);
         auto reader = s.WatchLoops(context.get(), r);
         v1::LoopEvent event;
         while (reader->Read(&event)) {
         }
         return reader->Finish();
       }},
  };
}

TEST_F(BadInput, EveryMalformedRequestGetsItsCodeAndChangesNothing) {
  ASSERT_TRUE(Submit(*stub_, good_).ok());  // a robot with one frame, so that an earlier capture time is "earlier"
  std::vector<Case> cases = SubmitCases();
  const std::vector<Case> others = OtherCases();
  cases.insert(cases.end(), others.begin(), others.end());
  cases.push_back({"capture time earlier than the robot's last frame", Code::INVALID_ARGUMENT,
                   [r = Good([](auto& x) { x.set_capture_time_us(999'000'000); })](v1::PlaceRecognition::Stub& s) {
                     return Submit(s, r);
                   }});
  cases.push_back({"the stored frame sent again", Code::ALREADY_EXISTS,
                   [r = good_](v1::PlaceRecognition::Stub& s) { return Submit(s, r); }});
  ASSERT_GE(cases.size(), 30u);

  const v1::GetStatsResponse before = Stats();
  for (const Case& c : cases) {
    const grpc::Status status = c.call(*stub_);
    EXPECT_EQ(status.error_code(), c.expected) << c.name << ": " << status.error_message();
    EXPECT_FALSE(status.error_message().empty()) << c.name;
  }
  const v1::GetStatsResponse after = Stats();
  EXPECT_EQ(after.scenes(), before.scenes());
  EXPECT_EQ(after.objects(), before.objects());
  EXPECT_EQ(after.descriptors(), before.descriptors());
  EXPECT_EQ(after.loops(), before.loops());
  EXPECT_EQ(after.robots(), before.robots());
  EXPECT_EQ(after.rehearsed_frames(), before.rehearsed_frames());

  // Still serving: the next good frame (the same photo again, so it is
  // rehearsed into the robot's scene rather than stored) is answered.
  ASSERT_TRUE(Submit(*stub_, Good([](auto& r) { r.set_capture_time_us(1'010'000'000); })).ok());
  const v1::GetStatsResponse last = Stats();
  EXPECT_EQ(last.scenes() + last.rehearsed_frames(), before.scenes() + before.rehearsed_frames() + 1);
  EXPECT_EQ(server_.Terminate(), 0) << server_.log();
}

TEST_F(BadInput, AStreamAnswersABadFrameAndGoesOn) {
  auto context = ContextWithDeadline(60);
  auto stream = stub_->StreamFrames(context.get());
  ASSERT_TRUE(stream->Write(Good([](auto& r) { r.set_image("garbage"); })));
  ASSERT_TRUE(stream->Write(good_));
  ASSERT_TRUE(stream->Write(Good([](auto& r) { r.set_robot_id("someone-else"); r.set_capture_time_us(1'020'000'000); })));
  stream->WritesDone();
  std::vector<v1::FrameResult> results;
  v1::FrameResult result;
  while (stream->Read(&result)) results.push_back(result);
  ASSERT_TRUE(stream->Finish().ok());
  ASSERT_EQ(results.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(results[static_cast<std::size_t>(i)].sequence(), i);
  ASSERT_TRUE(results[0].has_error());
  EXPECT_EQ(results[0].error().code(), static_cast<int>(Code::INVALID_ARGUMENT));
  ASSERT_TRUE(results[1].has_result()) << results[1].error().message();
  ASSERT_TRUE(results[2].has_error()) << "a stream carries one robot's frames";
  EXPECT_EQ(Stats().scenes(), 1);
}

}  // namespace
}  // namespace placerec::testing
