#include "tests/server/server_test_support.h"

#include <grpcpp/support/client_interceptor.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>

#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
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

namespace {

grpc::ChannelArguments LargeMessages() {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  return args;
}

// Adds `x-placerec-map: MAP` to the metadata of every call of its channel.
class MapMetadata final : public grpc::experimental::Interceptor {
 public:
  explicit MapMetadata(const std::string& map) : map_(map) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace("x-placerec-map", map_);
    }
    methods->Proceed();
  }

 private:
  const std::string map_;
};

class MapMetadataFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit MapMetadataFactory(std::string map) : map_(std::move(map)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(grpc::experimental::ClientRpcInfo* /*info*/) override {
    return new MapMetadata(map_);  // gRPC owns interceptors by raw pointer and deletes them
  }

 private:
  const std::string map_;
};

}  // namespace

std::unique_ptr<v1::PlaceRecognition::Stub> Connect(const std::string& address) {
  return v1::PlaceRecognition::NewStub(
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), LargeMessages()));
}

std::unique_ptr<v1::PlaceRecognition::Stub> ConnectToMap(const std::string& address, const std::string& map) {
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(std::make_unique<MapMetadataFactory>(map));
  return v1::PlaceRecognition::NewStub(grpc::experimental::CreateCustomChannelWithInterceptors(
      address, grpc::InsecureChannelCredentials(), LargeMessages(), std::move(interceptors)));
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

std::vector<v1::FrameResult> StreamRobotGated(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames,
                                              const std::function<void(const SequenceFrame&)>& before_write,
                                              std::atomic<int>* answered) {
  std::unique_ptr<grpc::ClientContext> context = ContextWithDeadline(300);
  auto stream = stub.StreamFrames(context.get());
  std::vector<v1::FrameResult> results;
  std::thread reader([&] {
    v1::FrameResult result;
    while (stream->Read(&result)) {
      results.push_back(result);
      if (answered != nullptr) ++*answered;
    }
  });
  for (const SequenceFrame& frame : frames) {
    before_write(frame);
    if (!stream->Write(FrameRequestOf(frame))) break;
  }
  stream->WritesDone();
  reader.join();
  const grpc::Status status = stream->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  return results;
}

std::vector<v1::FrameResult> StreamRobot(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames,
                                         std::chrono::steady_clock::time_point start, double pace,
                                         std::atomic<int>* answered) {
  const auto wait_for_capture_time = [&](const SequenceFrame& frame) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>(frame.time * pace)));
  };
  return StreamRobotGated(stub, frames, wait_for_capture_time, answered);
}

std::map<std::string, std::vector<v1::FrameResult>> StreamInCaptureOrder(v1::PlaceRecognition::Stub& stub,
                                                                         const std::vector<SequenceFrame>& frames) {
  std::map<std::string, std::vector<SequenceFrame>> by_robot;
  for (const SequenceFrame& f : frames) by_robot[f.robot.value].push_back(f);
  std::atomic<int> answered{0};
  const auto wait_for_earlier = [&](const SequenceFrame& frame) {
    const int earlier = static_cast<int>(
        std::count_if(frames.begin(), frames.end(), [&](const SequenceFrame& f) { return f.time < frame.time; }));
    const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (answered < earlier && std::chrono::steady_clock::now() < limit) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  };
  std::map<std::string, std::vector<v1::FrameResult>> answers;
  std::vector<std::thread> robots;
  for (const auto& [robot, own] : by_robot) {
    std::vector<v1::FrameResult>& out = answers[robot];
    robots.emplace_back([&, own = &own, out = &out] { *out = StreamRobotGated(stub, *own, wait_for_earlier, &answered); });
  }
  for (std::thread& t : robots) t.join();
  return answers;
}

StreamedLoops StreamSequence(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames) {
  const std::map<std::string, std::vector<v1::FrameResult>> answers = StreamInCaptureOrder(stub, frames);
  StreamedLoops streamed;
  for (const auto& [robot, results] : answers) {
    for (const v1::FrameResult& r : results) {
      EXPECT_TRUE(r.has_result()) << robot << ": " << r.error().message();
      if (r.has_result()) streamed.index_of_scene[r.result().scene_id()] = std::stoi(r.result().frame_id());
    }
  }
  for (const auto& [robot, results] : answers) {
    for (const v1::FrameResult& r : results) {
      for (const v1::LoopMatch& loop : r.result().loops()) {
        const auto matched = streamed.index_of_scene.find(loop.scene_id());
        EXPECT_NE(matched, streamed.index_of_scene.end()) << "a loop to a scene not streamed";
        if (matched == streamed.index_of_scene.end()) continue;
        streamed.loops.insert({std::stoi(r.result().frame_id()), matched->second});
        ++streamed.loop_answers;
      }
    }
  }
  return streamed;
}

std::set<IndexPair> OfflineLoops(const std::vector<SequenceFrame>& frames) {
  Pipeline pipeline{PipelineOptions{}};
  PlaceDatabase database{PlaceDatabaseOptions{}};
  std::map<std::int64_t, int> index_of_scene;
  std::set<IndexPair> loops;
  for (const SequenceFrame& frame : frames) {
    const std::vector<std::uint8_t> bytes = ReadFileBytes(frame.path);
    Result<SceneDescription> scene = pipeline.DescribeEncoded(bytes);
    EXPECT_TRUE(scene.ok()) << scene.status().ToString();
    if (!scene.ok()) continue;
    Result<Decision> decision = database.Decide(*scene, frame.robot, frame.time);
    EXPECT_TRUE(decision.ok());
    if (!decision.ok()) continue;
    database.Apply(*decision);
    index_of_scene[decision->scene.id.value] = frame.index;
    for (const Loop& loop : decision->loops) loops.insert({frame.index, index_of_scene.at(loop.scene.value)});
  }
  return loops;
}

}  // namespace placerec::testing
