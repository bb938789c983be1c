#include "clients/load/robot_load.h"

#include <algorithm>
#include <mutex>
#include <thread>

#include "clients/frame_stream.h"
#include "clients/interrupt.h"
#include "clients/time_text.h"

namespace placerec::cli::load {
namespace {

using Clock = std::chrono::steady_clock;

// Builds the robot's requests: images in turn, capture times strictly
// increasing (the wall clock, or one microsecond after the last).
class FrameSource {
 public:
  explicit FrameSource(const RobotRun& run)
      : robot_("load-" + std::to_string(run.index)), images_(run.images) {}

  placerec::v1::SubmitImageRequest Next() {
    placerec::v1::SubmitImageRequest request;
    last_capture_us_ = std::max(last_capture_us_ + 1, NowUs());
    request.set_robot_id(robot_);
    request.set_capture_time_us(last_capture_us_);
    request.set_image(images_[static_cast<std::size_t>(count_ % static_cast<long>(images_.size()))]);
    request.set_frame_id(robot_ + "/" + std::to_string(count_));
    ++count_;
    return request;
  }

 private:
  std::string robot_;
  const std::vector<std::string>& images_;
  long count_ = 0;
  std::int64_t last_capture_us_ = 0;
};

// Open loop: when frame k of this robot is due (always `start` in closed loop).
class Schedule {
 public:
  Schedule(const LoadOptions& options, const RobotRun& run)
      : start_(run.start),
        interval_(options.open_loop() ? std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(1.0 / options.rate))
                                      : Clock::duration::zero()),
        phase_(interval_ * run.index / options.robots) {}

  Clock::time_point Due(long k) const { return start_ + phase_ + interval_ * k; }

 private:
  Clock::time_point start_;
  Clock::duration interval_;
  Clock::duration phase_;
};

bool MoreFramesWanted(const LoadOptions& options, long k) {
  return options.frames <= 0 || k < options.frames;
}

double Milliseconds(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

Clock::duration IdleLimit(const Connection& server) {
  return std::chrono::duration_cast<Clock::duration>(server.timeout());
}

// The answers of one stream, recorded from gRPC's threads.
class StreamTally {
 public:
  void Answer(const placerec::v1::FrameResult& answer, Clock::duration latency) {
    std::lock_guard lock(mu_);
    if (answer.has_error()) {
      ++tally_.answers[GrpcCodeName(answer.error().code())];
      return;
    }
    ++tally_.accepted;
    ++tally_.answers["OK"];
    tally_.latency_ms.push_back(Milliseconds(latency));
  }

  // The sender's own counts; only its thread calls these while the stream runs.
  RobotTally& sender_side() { return tally_; }

  RobotTally Take(const grpc::Status& end) {
    std::lock_guard lock(mu_);
    if (!end.ok()) ++tally_.stream_errors[GrpcCodeName(static_cast<int>(end.error_code()))];
    tally_.unanswered = tally_.sent - tally_.answered();
    return std::move(tally_);
  }

 private:
  std::mutex mu_;
  RobotTally tally_;  // answers/accepted/latency_ms guarded by mu_; due/sent/dropped_* by the sender thread
};

void SendClosedLoop(FrameStream& stream, FrameSource& source, const LoadOptions& options, const RobotRun& run,
                    const Connection& server, RobotTally& counts) {
  for (long k = 0; MoreFramesWanted(options, k) && Clock::now() < run.end && !Interrupted(); ++k) {
    // Ended, or idle: Finish then cancels the call as DEADLINE_EXCEEDED.
    if (stream.WaitToSend(options.effective_window(), IdleLimit(server)) != FrameStream::Wait::kReady) return;
    ++counts.due;
    if (stream.TrySend(source.Next())) ++counts.sent;
  }
}

void SendOpenLoop(FrameStream& stream, FrameSource& source, const LoadOptions& options, const RobotRun& run,
                  RobotTally& counts) {
  const Schedule schedule(options, run);
  const int window = options.effective_window();
  for (long k = 0; MoreFramesWanted(options, k) && schedule.Due(k) < run.end; ++k) {
    if (SleepUnlessInterrupted(schedule.Due(k) - Clock::now()) || stream.ended()) return;
    ++counts.due;
    if (window > 0 && stream.unanswered() >= window) {
      ++counts.dropped_window;
    } else if (stream.TrySend(source.Next())) {
      ++counts.sent;
    } else {
      ++counts.dropped_flow_control;
    }
  }
}

}  // namespace

RobotTally RunStreamRobot(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                          const LoadOptions& options, const RobotRun& run) {
  StreamTally tally;
  FrameSource source(run);
  grpc::Status end;
  {
    FrameStream stream(stub, server,
                       [&tally](const placerec::v1::FrameResult& answer, Clock::duration latency) {
                         tally.Answer(answer, latency);
                       });
    stream.Start();
    if (options.open_loop()) {
      SendOpenLoop(stream, source, options, run, tally.sender_side());
    } else {
      SendClosedLoop(stream, source, options, run, server, tally.sender_side());
    }
    end = stream.Finish(IdleLimit(server));
  }
  return tally.Take(end);
}

RobotTally RunUnaryRobot(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                         const LoadOptions& options, const RobotRun& run) {
  RobotTally tally;
  FrameSource source(run);
  const Schedule schedule(options, run);
  // Closed loop too waits for the common start, from which the run's rate is measured.
  if (SleepUnlessInterrupted(run.start - Clock::now())) return tally;
  for (long k = 0; MoreFramesWanted(options, k) && !Interrupted(); ++k) {
    if (options.open_loop()) {
      if (schedule.Due(k) >= run.end || SleepUnlessInterrupted(schedule.Due(k) - Clock::now())) break;
    } else if (Clock::now() >= run.end) {
      break;
    }
    ++tally.due;
    ++tally.sent;
    grpc::ClientContext context;
    server.PrepareCall(context);
    placerec::v1::SubmitImageResponse response;
    const Clock::time_point sent_at = Clock::now();
    const grpc::Status status = stub.SubmitImage(&context, source.Next(), &response);
    ++tally.answers[GrpcCodeName(static_cast<int>(status.error_code()))];
    if (status.ok()) {
      ++tally.accepted;
      tally.latency_ms.push_back(Milliseconds(Clock::now() - sent_at));
    } else if (status.error_code() == grpc::StatusCode::UNAVAILABLE ||
               status.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
               status.error_code() == grpc::StatusCode::PERMISSION_DENIED) {
      ++tally.stream_errors[GrpcCodeName(static_cast<int>(status.error_code()))];
      break;
    }
    // Open loop: the slots that passed during the call were missed.
    while (options.open_loop() && MoreFramesWanted(options, k + 1) && schedule.Due(k + 1) < Clock::now() &&
           schedule.Due(k + 1) < run.end) {
      ++k;
      ++tally.due;
      ++tally.dropped_busy;
    }
  }
  return tally;
}

}  // namespace placerec::cli::load
