// What the server tests share: a real server on a temporary database, a
// stub to it, and the shared sequences as requests.
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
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

// A client context with a deadline `seconds` from now.
std::unique_ptr<grpc::ClientContext> ContextWithDeadline(double seconds);

// A shared sequence (relative to the data root) read whole; empty when absent.
std::vector<SequenceFrame> LoadSequence(const std::string& relative);

// The request for one frame of a sequence (capture time in microseconds).
v1::SubmitImageRequest FrameRequestOf(const SequenceFrame& frame);

// A loop as (query sequence index, matched sequence index).
using IndexPair = std::pair<int, int>;

// Streams frames (all of one robot) in order over one StreamFrames call and
// returns the answers in order. Between frames it waits until `pace` times
// the frame's capture time has passed since `start`, so that several robots
// streaming at once are decided close to capture order.
std::vector<v1::FrameResult> StreamRobot(v1::PlaceRecognition::Stub& stub, const std::vector<SequenceFrame>& frames,
                                         std::chrono::steady_clock::time_point start, double pace);

}  // namespace placerec::testing
