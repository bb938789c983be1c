// What the server tests share: a real server on a temporary database, a
// stub to it, and the shared sequences as requests.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "core/sequence.h"
#include "placerec/v1/placerec.grpc.pb.h"
#include "tests/server_process.h"

namespace placerec::testing {

// A fresh temporary folder, removed with the object.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::unique_ptr<v1::PlaceRecognition::Stub> Connect(const std::string& address);
// A stub whose every call carries `x-placerec-map: MAP` metadata (server/maps.h).
std::unique_ptr<v1::PlaceRecognition::Stub> ConnectToMap(const std::string& address, const std::string& map);

// A client context with a deadline `seconds` from now.
std::unique_ptr<grpc::ClientContext> ContextWithDeadline(double seconds);

// A shared sequence (relative to the data root) read whole; empty when absent.
std::vector<SequenceFrame> LoadSequence(const std::string& relative);

// The request for one frame of a sequence (capture time in microseconds).
v1::SubmitImageRequest FrameRequestOf(const SequenceFrame& frame);

// A loop as (query sequence index, matched sequence index).
using IndexPair = std::pair<int, int>;

// Streams frames (all of one robot) in order over one StreamFrames call,
// calling before_write(frame) before each is sent, and returns the answers
// in order. Each answer read adds one to `answered` when given.
std::vector<v1::FrameResult> StreamRobotGated(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames,
                                              const std::function<void(const SequenceFrame&)>& before_write,
                                              std::atomic<int>* answered);

// Streams frames (all of one robot) in order over one StreamFrames call and
// returns the answers in order. Between frames it waits until `pace` times
// the frame's capture time has passed since `start`, so that several robots
// streaming at once are decided close to capture order. Each answer read
// adds one to `answered` when given (a test paces itself by it).
std::vector<v1::FrameResult> StreamRobot(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames,
                                         std::chrono::steady_clock::time_point start, double pace,
                                         std::atomic<int>* answered = nullptr);

// What a server answered a sequence streamed in capture order.
struct StreamedLoops {
  std::map<std::int64_t, int> index_of_scene;  // scene id -> sequence index (frame ids are the indices)
  std::set<IndexPair> loops;                   // (query index, matched index)
  int loop_answers = 0;                        // loops in the answers, each once
};

// StreamInCaptureOrder, then the answers' scenes and loops; every answer
// must be a result.
StreamedLoops StreamSequence(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames);

// The loops of the frames run in order through core in this process.
std::set<IndexPair> OfflineLoops(const std::vector<SequenceFrame>& frames);

// Streams each robot's frames on a StreamFrames call of its own, all robots
// at once, each frame sent only once every frame of an earlier capture time
// (of any robot) is answered: the server decides them in capture order, as
// OfflineLoops does, however fast it is. The answers by robot id.
std::map<std::string, std::vector<v1::FrameResult>> StreamInCaptureOrder(v1::PlaceRecognition::Stub& stub,
                                                                         const std::vector<SequenceFrame>& frames);

}  // namespace placerec::testing
