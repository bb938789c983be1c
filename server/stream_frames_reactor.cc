#include "server/stream_frames_reactor.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <map>
#include <mutex>

#include "server/convert.h"
#include "server/service.h"

namespace placerec::server {
namespace {

// Flow control: the next frame is read only while fewer than
// context.stream_window frames of this stream are in flight or waiting to be
// written, so a fast robot is held back by the transport rather than
// buffered here. Frames are answered in the order read; a frame's own error
// (bad input, queue full) is an answer, not the end of the stream.
//
// Every gRPC operation (StartRead, StartWrite, Finish) is decided under
// mutex_ and started after releasing it (style.md: no lock across a reactor
// callback). Finish is started only when no read, write or frame is
// outstanding, so nothing touches the reactor after it is deleted.
class StreamFramesReactor final : public grpc::ServerBidiReactor<v1::SubmitImageRequest, v1::FrameResult> {
 public:
  StreamFramesReactor(const ServedMaps& maps, grpc::CallbackServerContext* call)
      : maps_(maps), context_(maps.shared()), call_(call), start_(Clock::now()) {
    // An unauthorized stream ends before its first read; each frame's robot
    // id is checked as it comes (Accept).
    if (Status s = context_.authorizer.Authorize(*call_, Rpc::kStreamFrames); !s.ok()) {
      LogRejected("StreamFrames", call_, s);
      finished_ = true;
      final_status_ = ToGrpcStatus(s);
      Finish(final_status_);
      return;
    }
    reading_ = true;
    StartRead(&incoming_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      {
        std::lock_guard lock(mutex_);
        reading_ = false;
        input_done_ = true;
      }
      Step();
      return;
    }
    std::int64_t sequence = 0;
    {
      std::lock_guard lock(mutex_);
      sequence = next_sequence_++;
    }
    Accept(sequence);  // reading_ stays set until the read buffer has been taken
    {
      std::lock_guard lock(mutex_);
      reading_ = false;
    }
    Step();
  }

  void OnWriteDone(bool ok) override {
    {
      std::lock_guard lock(mutex_);
      writing_ = false;
      if (!ok) broken_ = true;
    }
    Step();
  }

  void OnCancel() override {
    cancelled_ = true;
    {
      std::lock_guard lock(mutex_);
      broken_ = true;
    }
    Step();
  }

  void OnDone() override {
    context_.metrics.RecordRequest("StreamFrames", final_status_.error_code(),
                                   std::chrono::duration<double>(Clock::now() - start_).count());
    delete this;
  }

 private:
  // Validates and admits the frame just read, to the map it names; an
  // answer now if refused.
  void Accept(std::int64_t sequence) {
    const v1::SubmitImageRequest& request = incoming_;
    const Result<ServiceContext*> map =
        maps_.Authorize(*call_, Rpc::kStreamFrames, request.map_id(), request.robot_id());
    Status status = map.status();
    if (status.ok()) status = ValidateSubmit(request, context_.limits, WallMicros());
    if (status.ok()) {
      std::lock_guard lock(mutex_);
      if (robot_.value.empty()) robot_.value = request.robot_id();
      if (request.robot_id() != robot_.value) {
        status = InvalidArgumentError("this stream carries the frames of robot " + robot_.value + ", not " +
                                      request.robot_id());
      }
    }
    const std::string frame_id = request.frame_id();
    if (status.ok()) {
      const RobotId robot{request.robot_id()};
      {
        std::lock_guard lock(mutex_);
        ++in_flight_;
      }
      ServiceContext& context = **map;
      status = context.processor.SubmitFrame(
          ToFrameRequest(request, call_, [this] { return cancelled_.load(); }),
          [this, &context, sequence, robot, frame_id](Result<FrameOutcome> outcome) {
            RecordFrameOutcome(context, robot, outcome);
            Answer(sequence, frame_id, outcome.ok() ? Status::Ok() : outcome.status(),
                   outcome.ok() ? &*outcome : nullptr, /*was_in_flight=*/true);
            Step();
          });
      if (!status.ok()) {
        std::lock_guard lock(mutex_);
        --in_flight_;
      }
    }
    if (!status.ok()) {
      LogRejected("StreamFrames", call_, status);
      Answer(sequence, frame_id, status, nullptr, /*was_in_flight=*/false);
    }
  }

  // Records the answer of one frame (outcome when ok).
  void Answer(std::int64_t sequence, const std::string& frame_id, const Status& status, const FrameOutcome* outcome,
              bool was_in_flight) {
    v1::FrameResult result;
    result.set_sequence(sequence);
    if (outcome != nullptr) {
      ToProto(*outcome, result.mutable_result());
      result.mutable_result()->set_frame_id(frame_id);
    } else {
      v1::FrameError* error = result.mutable_error();
      error->set_code(static_cast<int>(status.code()));
      error->set_message(ToGrpcStatus(status).error_message());
      error->set_frame_id(frame_id);
    }
    std::lock_guard lock(mutex_);
    if (was_in_flight) --in_flight_;
    answers_.emplace(sequence, std::move(result));
  }

  // Decides the next gRPC operations under the lock, starts them after.
  void Step() {
    bool read = false;
    bool write = false;
    bool finish = false;
    {
      std::lock_guard lock(mutex_);
      if (finished_) return;
      const auto next = answers_.find(next_to_write_);
      if (!writing_ && !broken_ && next != answers_.end()) {
        outgoing_ = std::move(next->second);
        answers_.erase(next);
        ++next_to_write_;
        writing_ = write = true;
      }
      const int outstanding = in_flight_ + static_cast<int>(answers_.size()) + (writing_ ? 1 : 0);
      if (!reading_ && !input_done_ && !broken_ && outstanding < context_.stream_window) {
        reading_ = read = true;
      }
      const bool drained = answers_.empty() || broken_;
      if (!reading_ && !writing_ && in_flight_ == 0 && drained && (input_done_ || broken_)) {
        finished_ = finish = true;
        final_status_ = broken_ ? grpc::Status(grpc::StatusCode::CANCELLED, "the stream was cancelled")
                                : grpc::Status::OK;
      }
    }
    if (write) StartWrite(&outgoing_);
    if (read) StartRead(&incoming_);
    if (finish) Finish(final_status_);
  }

  const ServedMaps& maps_;
  ServiceContext& context_;  // what every map shares: the authorizer, metrics, limits, window
  grpc::CallbackServerContext* const call_;
  const Clock::time_point start_;
  std::atomic<bool> cancelled_{false};

  std::mutex mutex_;
  v1::SubmitImageRequest incoming_;  // the read buffer; touched only while reading_ is false after OnReadDone
  v1::FrameResult outgoing_;         // the write buffer; guarded by writing_
  RobotId robot_;                    // the stream's robot (its first frame's); guarded by mutex_
  std::map<std::int64_t, v1::FrameResult> answers_;  // answered, not yet written; guarded by mutex_
  std::int64_t next_sequence_ = 0;   // guarded by mutex_
  std::int64_t next_to_write_ = 0;   // guarded by mutex_
  int in_flight_ = 0;                // frames admitted or being answered; guarded by mutex_
  bool reading_ = false;             // guarded by mutex_
  bool writing_ = false;             // guarded by mutex_
  bool input_done_ = false;          // the client finished sending; guarded by mutex_
  bool broken_ = false;              // cancelled or a write failed; guarded by mutex_
  bool finished_ = false;            // Finish started; guarded by mutex_
  grpc::Status final_status_;
};

}  // namespace

grpc::ServerBidiReactor<v1::SubmitImageRequest, v1::FrameResult>* StartStreamFrames(
    const ServedMaps& maps, grpc::CallbackServerContext* call) {
  // gRPC's callback API owns reactors by raw pointer: it calls OnDone, which deletes.
  return new StreamFramesReactor(maps, call);
}

}  // namespace placerec::server
