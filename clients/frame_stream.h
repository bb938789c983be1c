// One robot's StreamFrames call on gRPC's callback API. Frames go out one
// write at a time, as fast as the server's flow control accepts them (the
// server reads a frame only when it has room); answers arrive on a gRPC
// thread and are handed to a callback with the frame's latency.
//
//   FrameStream stream(*stub, connection, [&](const FrameResult& r, Duration latency) { ... });
//   stream.Start();
//   for (auto& request : requests) {
//     if (stream.WaitToSend(/*max_unanswered=*/8, idle) != FrameStream::Wait::kReady) break;
//     stream.TrySend(std::move(request));
//   }
//   grpc::Status status = stream.Finish(idle);   // half-closes, waits for the last answer
//
// A write is "in flight" from TrySend until gRPC has handed it to the
// transport; while it is, TrySend refuses the next frame (that is what an
// open-loop sender counts as dropped by flow control). The destructor
// cancels a call that has not finished and waits for it to end.
// Thread-safe: one thread sends; the callback runs on gRPC's threads, one
// answer at a time, in the order the frames were sent.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <utility>

#include "clients/grpc_client.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {

class FrameStream final
    : public grpc::ClientBidiReactor<placerec::v1::SubmitImageRequest, placerec::v1::FrameResult> {
 public:
  using Clock = std::chrono::steady_clock;
  using AnswerCallback =
      std::function<void(const placerec::v1::FrameResult& answer, Clock::duration latency)>;

  enum class Wait {
    kReady,  // a frame can be sent now
    kEnded,  // the call is over (or its write side is): nothing more can be sent
    kIdle,   // nothing came back from the server for the idle limit
  };

  FrameStream(placerec::v1::PlaceRecognition::Stub& stub, const Connection& connection,
              AnswerCallback on_answer);
  ~FrameStream() override;
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  // Starts the call. Call once, before anything else.
  void Start();

  // Blocks until no write is in flight and fewer than `max_unanswered` frames
  // (0: no limit) are waiting for their answer, or the call ended, or nothing
  // happened on the call for `idle`.
  Wait WaitToSend(int max_unanswered, Clock::duration idle);

  // Starts writing `request` and returns its sequence number in the stream;
  // nullopt (nothing sent) when a write is in flight or the call is over.
  std::optional<std::int64_t> TrySend(placerec::v1::SubmitImageRequest request);

  // Frames sent and not yet answered.
  std::int64_t unanswered() const;
  bool ended() const;

  // Half-closes the stream (after the write in flight, if any), waits for the
  // answers and the end of the call, and returns its status. When nothing
  // arrives for `idle` it cancels the call and returns DEADLINE_EXCEEDED.
  grpc::Status Finish(Clock::duration idle);

  // Cancels the call; the sender's next wait returns kEnded.
  void Cancel();

 private:
  struct SentFrame {
    std::int64_t sequence;
    Clock::time_point start;
  };
  // What a callback decided, done after the lock is released.
  struct Followup {
    bool writes_done = false;
    bool remove_hold = false;
  };

  void OnWriteDone(bool ok) override;
  void OnReadDone(bool ok) override;
  void OnDone(const grpc::Status& status) override;

  // Starts WritesDone (when asked and no write is in flight) and releases the
  // hold once the write side is over and no write is in flight. Require mu_.
  Followup CloseWritesLocked();
  Followup ReleaseHoldLocked();
  void Apply(Followup followup);
  std::optional<Clock::duration> TakeLatencyLocked(std::int64_t sequence, Clock::time_point now);

  AnswerCallback on_answer_;
  placerec::v1::PlaceRecognition::Stub& stub_;
  grpc::ClientContext context_;
  placerec::v1::SubmitImageRequest pending_;  // the write in flight (gRPC reads it until OnWriteDone)
  placerec::v1::FrameResult answer_;          // the read in flight

  mutable std::mutex mu_;
  std::condition_variable changed_;
  // Guarded by mu_:
  bool started_ = false;
  bool write_in_flight_ = false;
  bool close_requested_ = false;  // no more frames; WritesDone after the write in flight
  bool hold_ = false;             // our hold on the call (released when the write side is over)
  bool write_side_over_ = false;  // WritesDone started, a write failed, or cancelled
  bool done_ = false;             // OnDone ran
  grpc::Status status_;
  std::int64_t sent_ = 0;
  std::int64_t answered_ = 0;
  std::deque<SentFrame> unanswered_frames_;
  Clock::time_point last_event_;  // last send, write completion or answer
};

}  // namespace placerec::cli
