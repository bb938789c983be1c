#include "clients/frame_stream.h"

#include <cstdio>
#include <string>

namespace placerec::cli {

using placerec::v1::FrameResult;
using placerec::v1::SubmitImageRequest;

FrameStream::FrameStream(placerec::v1::PlaceRecognition::Stub& stub, const Connection& connection,
                         AnswerCallback on_answer)
    : on_answer_(std::move(on_answer)), stub_(stub) {
  connection.PrepareStream(context_);
}

FrameStream::~FrameStream() {
  std::unique_lock lock(mu_);
  if (!started_) return;
  if (!done_) {
    lock.unlock();
    Cancel();
    lock.lock();
  }
  changed_.wait(lock, [this] { return done_; });
}

void FrameStream::Start() {
  {
    std::lock_guard lock(mu_);
    started_ = true;
    hold_ = true;
    last_event_ = Clock::now();
  }
  stub_.async()->StreamFrames(&context_, this);
  // The hold keeps OnDone back while the sender may still start writes from
  // its own thread (outside the reactor's flow).
  AddHold();
  StartRead(&answer_);
  StartCall();
}

FrameStream::Wait FrameStream::WaitToSend(int max_unanswered, Clock::duration idle) {
  std::unique_lock lock(mu_);
  while (true) {
    if (done_ || write_side_over_ || close_requested_) return Wait::kEnded;
    const bool window_open = max_unanswered <= 0 || sent_ - answered_ < max_unanswered;
    if (!write_in_flight_ && window_open) return Wait::kReady;
    if (Clock::now() - last_event_ >= idle) return Wait::kIdle;
    changed_.wait_until(lock, last_event_ + idle);
  }
}

std::optional<std::int64_t> FrameStream::TrySend(SubmitImageRequest request) {
  std::int64_t sequence = 0;
  {
    std::lock_guard lock(mu_);
    if (done_ || write_side_over_ || close_requested_ || write_in_flight_) return std::nullopt;
    write_in_flight_ = true;
    pending_ = std::move(request);
    sequence = sent_++;
    last_event_ = Clock::now();
    unanswered_frames_.push_back({sequence, last_event_});
  }
  StartWrite(&pending_);
  return sequence;
}

std::int64_t FrameStream::unanswered() const {
  std::lock_guard lock(mu_);
  return sent_ - answered_;
}

bool FrameStream::ended() const {
  std::lock_guard lock(mu_);
  return done_ || write_side_over_;
}

grpc::Status FrameStream::Finish(Clock::duration idle) {
  Followup followup;
  {
    std::lock_guard lock(mu_);
    close_requested_ = true;
    followup = CloseWritesLocked();
  }
  Apply(followup);
  std::unique_lock lock(mu_);
  while (!done_) {
    if (Clock::now() - last_event_ >= idle) {
      lock.unlock();
      Cancel();
      lock.lock();
      changed_.wait(lock, [this] { return done_; });
      const double seconds = std::chrono::duration<double>(idle).count();
      char message[64];
      std::snprintf(message, sizeof message, "no answer from the server for %g s", seconds);
      return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, message);
    }
    changed_.wait_until(lock, last_event_ + idle);
  }
  return status_;
}

void FrameStream::Cancel() {
  context_.TryCancel();
  Followup followup;
  {
    std::lock_guard lock(mu_);
    write_side_over_ = true;
    followup = ReleaseHoldLocked();
    changed_.notify_all();
  }
  Apply(followup);
}

void FrameStream::OnWriteDone(bool ok) {
  Followup followup;
  {
    std::lock_guard lock(mu_);
    write_in_flight_ = false;
    last_event_ = Clock::now();
    // A failed write means the call is ending (the server finished it or it
    // was cancelled).
    if (!ok) write_side_over_ = true;
    followup = write_side_over_ ? ReleaseHoldLocked() : CloseWritesLocked();
    changed_.notify_all();
  }
  Apply(followup);
}

void FrameStream::OnReadDone(bool ok) {
  if (!ok) {
    // The server ended the call (or it was cancelled): nothing more can be
    // sent, so let it finish.
    Followup followup;
    {
      std::lock_guard lock(mu_);
      write_side_over_ = true;
      followup = ReleaseHoldLocked();
      changed_.notify_all();
    }
    Apply(followup);
    return;
  }
  std::optional<Clock::duration> latency;
  {
    std::lock_guard lock(mu_);
    const Clock::time_point now = Clock::now();
    latency = TakeLatencyLocked(answer_.sequence(), now);
    ++answered_;
    last_event_ = now;
    changed_.notify_all();
  }
  on_answer_(answer_, latency.value_or(Clock::duration::zero()));
  StartRead(&answer_);
}

void FrameStream::OnDone(const grpc::Status& status) {
  std::lock_guard lock(mu_);
  status_ = status;
  done_ = true;
  write_side_over_ = true;
  // Notified under the lock: a waiter may destroy this object as soon as it
  // sees done_.
  changed_.notify_all();
}

FrameStream::Followup FrameStream::CloseWritesLocked() {
  if (!close_requested_ || write_in_flight_ || write_side_over_) return {};
  write_side_over_ = true;
  Followup followup = ReleaseHoldLocked();
  followup.writes_done = true;
  return followup;
}

// Only with no write in flight: a write started after OnDone would be on a
// finished call. OnWriteDone releases it otherwise.
FrameStream::Followup FrameStream::ReleaseHoldLocked() {
  if (!hold_ || write_in_flight_) return {};
  hold_ = false;
  return {.writes_done = false, .remove_hold = true};
}

void FrameStream::Apply(Followup followup) {
  // WritesDone first: once the hold is gone the call may finish.
  if (followup.writes_done) StartWritesDone();
  if (followup.remove_hold) RemoveHold();
}

// Answers come in the order sent; frames skipped over were never answered
// (the server cannot skip one, but a bad sequence number must not wedge us).
std::optional<FrameStream::Clock::duration> FrameStream::TakeLatencyLocked(std::int64_t sequence,
                                                                           Clock::time_point now) {
  while (!unanswered_frames_.empty() && unanswered_frames_.front().sequence < sequence) {
    unanswered_frames_.pop_front();
  }
  if (unanswered_frames_.empty() || unanswered_frames_.front().sequence != sequence) return std::nullopt;
  const Clock::time_point start = unanswered_frames_.front().start;
  unanswered_frames_.pop_front();
  return now - start;
}

}  // namespace placerec::cli
