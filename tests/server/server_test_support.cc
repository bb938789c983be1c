#include "tests/server/server_test_support.h"

#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "tests/test_data.h"

namespace placerec::testing {
namespace fs = std::filesystem;

TempDir::TempDir() {
  std::random_device rd;
  path_ = fs::temp_directory_path() / ("placerec-test-" + std::to_string(rd()) + std::to_string(rd()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

std::unique_ptr<v1::PlaceRecognition::Stub> Connect(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  return v1::PlaceRecognition::NewStub(
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
}

std::unique_ptr<grpc::ClientContext> ContextWithDeadline(double seconds) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::duration_cast<std::chrono::system_clock::duration>(
                            std::chrono::duration<double>(seconds)));
  return context;
}

std::vector<SequenceFrame> LoadSequence(const std::string& relative) {
  const std::optional<std::string> root = DataRoot();
  if (!root) return {};
  Result<std::vector<SequenceFrame>> frames = ReadSequence(*root + "/" + relative + "/sequence.txt");
  return frames.ok() ? *frames : std::vector<SequenceFrame>{};
}

v1::SubmitImageRequest FrameRequestOf(const SequenceFrame& frame) {
  v1::SubmitImageRequest request;
  request.set_robot_id(frame.robot.value);
  request.set_capture_time_us(static_cast<std::int64_t>(frame.time * 1e6));
  const std::vector<std::uint8_t> bytes = ReadFileBytes(frame.path);
  request.set_image(std::string(bytes.begin(), bytes.end()));
  request.set_frame_id(std::to_string(frame.index));
  return request;
}

std::vector<v1::FrameResult> StreamRobot(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames,
                                         std::chrono::steady_clock::time_point start, double pace) {
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(300);
  auto stream = stub.StreamFrames(context.get());
  std::vector<v1::FrameResult> results;
  std::thread reader([&] {
    v1::FrameResult result;
    while (stream->Read(&result)) results.push_back(result);
  });
  for (const SequenceFrame& frame : frames) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>(frame.time * pace)));
    if (!stream->Write(FrameRequestOf(frame))) break;
  }
  stream->WritesDone();
  reader.join();
  const grpc::Status status = stream->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  return results;
}

}  // namespace placerec::testing
