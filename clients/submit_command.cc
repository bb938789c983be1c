// placerec submit --robot ID (--sequence FILE | IMAGES...): streams frames to
// the server (StreamFrames, one stream per robot, the robots at once) and
// reports, frame by frame, the new scene and the loops it closed.
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "clients/commands.h"
#include "clients/file_io.h"
#include "clients/frame_stream.h"
#include "clients/grpc_client.h"
#include "clients/submit_report.h"
#include "clients/time_text.h"
#include "core/sequence.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {
namespace {

// Frames sent ahead of their answers per robot: enough to keep the server's
// queue fed, few enough that only this many images are in memory at once.
constexpr int kFramesAhead = 8;
// Sequence times at or above this (2001-09-09) are absolute epoch seconds;
// below, they are offsets from --start-time.
constexpr double kAbsoluteTimeSeconds = 1e9;
// SubmitImageRequest.frame_id is at most 128 bytes.
constexpr std::size_t kMaxFrameIdBytes = 128;

struct SubmitArgs {
  ConnectionFlags connection;
  std::string robot;
  std::string sequence;
  std::string start_time;
  std::vector<std::string> images;
};

struct UploadFrame {
  std::string path;
  std::int64_t capture_time_us = 0;
};

struct RobotUpload {
  std::string robot;
  std::vector<UploadFrame> frames;
};

// Without --start-time the sequence ends now: its relative times are put in
// the past, as a robot's frames would be.
std::int64_t DefaultStartUs(const std::vector<SequenceFrame>& frames) {
  double last_relative = 0;
  for (const SequenceFrame& frame : frames) {
    if (frame.time < kAbsoluteTimeSeconds) last_relative = std::max(last_relative, frame.time);
  }
  return NowUs() - static_cast<std::int64_t>(last_relative * 1e6);
}

// Each robot's frames of the sequence, robots in the order of their first frame.
Result<std::vector<RobotUpload>> PlanSequence(const SubmitArgs& args, std::optional<std::int64_t> start) {
  Result<std::vector<SequenceFrame>> frames = ReadSequence(args.sequence);
  if (!frames.ok()) return frames.status();
  const std::int64_t start_us = start ? *start : DefaultStartUs(*frames);
  std::vector<RobotUpload> robots;
  std::map<std::string, std::size_t> robot_slot;  // robot -> index in robots, in order of first frame
  for (const SequenceFrame& frame : *frames) {
    if (!args.robot.empty() && frame.robot.value != args.robot) continue;
    const auto [slot, added] = robot_slot.emplace(frame.robot.value, robots.size());
    if (added) robots.push_back({frame.robot.value, {}});
    const double offset_us = frame.time * 1e6;
    const std::int64_t capture_us = frame.time >= kAbsoluteTimeSeconds
                                        ? static_cast<std::int64_t>(offset_us)
                                        : start_us + static_cast<std::int64_t>(offset_us);
    robots[slot->second].frames.push_back({frame.path, capture_us});
  }
  if (robots.empty()) {
    return Status(StatusCode::kNotFound,
                  args.sequence + " has no frames" + (args.robot.empty() ? "" : " of robot " + args.robot));
  }
  return robots;
}

// IMAGES in the order given, each captured at its modification time, or 1 us
// after the previous frame when that is not later: the server wants strictly
// increasing capture times, and files copied together often share an mtime.
Result<std::vector<RobotUpload>> PlanImages(const SubmitArgs& args) {
  RobotUpload upload{args.robot, {}};
  std::int64_t previous_us = 0;
  for (const std::string& path : args.images) {
    struct stat info = {};
    if (::stat(path.c_str(), &info) != 0) return NotFoundError("cannot read " + path);
    const std::int64_t mtime_us =
        static_cast<std::int64_t>(info.st_mtim.tv_sec) * 1000000 + info.st_mtim.tv_nsec / 1000;
    previous_us = std::max(mtime_us, previous_us + 1);
    upload.frames.push_back({path, previous_us});
  }
  return std::vector<RobotUpload>{std::move(upload)};
}

placerec::v1::SubmitImageRequest MakeRequest(const std::string& robot, const UploadFrame& frame,
                                             std::string image) {
  placerec::v1::SubmitImageRequest request;
  request.set_robot_id(robot);
  request.set_capture_time_us(frame.capture_time_us);
  request.set_image(std::move(image));
  request.set_frame_id(std::filesystem::path(frame.path).filename().string().substr(0, kMaxFrameIdBytes));
  return request;
}

// Streams one robot's frames and reports each frame's outcome exactly once.
class RobotUploader {
 public:
  RobotUploader(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                const RobotUpload& upload, SubmitReport& report)
      : server_(server),
        upload_(upload),
        report_(report),
        reported_(upload.frames.size(), false),
        stream_(stub, server, [this](const placerec::v1::FrameResult& answer, FrameStream::Clock::duration) {
          OnAnswer(answer);
        }) {}

  void Run() {
    stream_.Start();
    const auto idle = std::chrono::duration_cast<FrameStream::Clock::duration>(server_.timeout());
    for (std::size_t i = 0; i < upload_.frames.size(); ++i) {
      // Ended, or idle: Finish then cancels the call as DEADLINE_EXCEEDED,
      // which DescribeRpcFailure words "no answer from server ADDR within S s".
      if (stream_.WaitToSend(kFramesAhead, idle) != FrameStream::Wait::kReady) break;
      SendFrame(i);
    }
    ReportUnanswered(stream_.Finish(idle));
  }

 private:
  void SendFrame(std::size_t index) {
    const UploadFrame& frame = upload_.frames[index];
    Result<std::string> image = ReadFileBytes(frame.path);
    if (!image.ok()) {
      MarkReported(index);
      report_.Failed(upload_.robot, frame.path, "LOCAL", image.status().message());
      return;
    }
    {
      std::lock_guard lock(mu_);
      frame_of_sequence_.push_back(index);
    }
    if (!stream_.TrySend(MakeRequest(upload_.robot, frame, std::move(*image)))) {
      std::lock_guard lock(mu_);
      frame_of_sequence_.pop_back();  // the call ended meanwhile: reported as unanswered
    }
  }

  void OnAnswer(const placerec::v1::FrameResult& answer) {
    std::size_t index = 0;
    {
      std::lock_guard lock(mu_);
      const std::int64_t sequence = answer.sequence();
      if (sequence < 0 || sequence >= static_cast<std::int64_t>(frame_of_sequence_.size())) return;
      index = frame_of_sequence_[static_cast<std::size_t>(sequence)];
      if (reported_[index]) return;
      reported_[index] = true;
    }
    report_.Answered(upload_.robot, upload_.frames[index].path, answer);
  }

  void MarkReported(std::size_t index) {
    std::lock_guard lock(mu_);
    reported_[index] = true;
  }

  // After the call ended: every frame without an outcome failed with the
  // stream's status (or was never sent because of it).
  void ReportUnanswered(const grpc::Status& status) {
    const grpc::Status cause =
        status.ok() ? grpc::Status(grpc::StatusCode::UNKNOWN, "the server ended the stream early") : status;
    const std::string code = GrpcCodeName(static_cast<int>(cause.error_code()));
    const std::string why = DescribeRpcFailure(server_, cause);
    long unanswered = 0;
    for (std::size_t i = 0; i < upload_.frames.size(); ++i) {
      {
        std::lock_guard lock(mu_);
        if (reported_[i]) continue;
      }
      ++unanswered;
      report_.Unanswered(upload_.robot, upload_.frames[i].path, code, why);
    }
    if (!status.ok() || unanswered > 0) report_.StreamFailed(upload_.robot, why, unanswered);
  }

  const Connection& server_;
  const RobotUpload& upload_;
  SubmitReport& report_;
  std::mutex mu_;
  // Guarded by mu_ (the answers arrive on gRPC's threads):
  std::vector<bool> reported_;
  std::vector<std::size_t> frame_of_sequence_;  // stream sequence number -> frame index
  FrameStream stream_;  // last: destroyed first, so no answer arrives into destroyed members
};

Status CheckArgs(const SubmitArgs& args) {
  if (args.sequence.empty() == args.images.empty()) {
    return InvalidArgumentError("give either --sequence FILE or IMAGES, not both or neither");
  }
  if (!args.images.empty() && args.robot.empty()) return InvalidArgumentError("IMAGES need --robot ID");
  if (!args.images.empty() && !args.start_time.empty()) {
    return InvalidArgumentError(
        "--start-time applies to --sequence only (IMAGES use their modification times)");
  }
  return Status::Ok();
}

int RunSubmit(const SubmitArgs& args) {
  if (Status s = CheckArgs(args); !s.ok()) {
    std::cerr << "placerec submit: " << s.message() << "\n";
    return kExitUsage;
  }
  std::optional<std::int64_t> start_us;
  if (!args.start_time.empty()) {
    Result<std::int64_t> start = ParseTimeUs(args.start_time);
    if (!start.ok()) {
      std::cerr << "placerec submit: --start-time: " << start.status().message() << "\n";
      return kExitUsage;
    }
    start_us = *start;
  }
  Result<std::vector<RobotUpload>> plan =
      args.sequence.empty() ? PlanImages(args) : PlanSequence(args, start_us);
  if (!plan.ok()) {
    std::cerr << "placerec submit: " << plan.status().message() << "\n";
    return kExitFailure;
  }
  Result<Connection> server = Connection::Open(args.connection);
  if (!server.ok()) return ReportOpenFailure(server.status());
  const auto stub = placerec::v1::PlaceRecognition::NewStub(server->channel());
  long total = 0;
  for (const RobotUpload& upload : *plan) total += static_cast<long>(upload.frames.size());
  SubmitReport report(server->json(), total);
  {
    std::vector<std::jthread> robots;
    for (const RobotUpload& upload : *plan) {
      robots.emplace_back([&, &upload = upload] {
        RunCatching("placerec submit", [&] {
          RobotUploader(*stub, *server, upload, report).Run();
          return kExitOk;
        });
      });
    }
  }
  report.Finish(static_cast<long>(plan->size()));
  return report.failed() > 0 ? kExitFailure : kExitOk;
}

}  // namespace

void AddSubmitCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SubmitArgs>();
  CLI::App* command = app.add_subcommand(
      "submit", "Stream frames to the server (StreamFrames) and report each frame's scene and loops");
  command->add_option("--robot", args->robot,
                      "the robot's id; with --sequence it keeps only that robot's frames");
  command
      ->add_option("--sequence", args->sequence,
                   "a sequence.txt (index path robot t_seconds): each robot's frames on its own stream")
      ->check(CLI::ExistingFile);
  command->add_option(
      "--start-time", args->start_time,
      "capture time of t = 0 in the sequence (seconds since the epoch or ISO-8601; default: so that "
      "the last frame is now); times of 1e9 s or more are taken as absolute");
  command
      ->add_option("IMAGES", args->images,
                   "photos in capture order (capture time = modification time, kept increasing)")
      ->check(CLI::ExistingFile);
  args->connection.Register(*command);
  command->callback(
      [args, &exit_code] { exit_code = RunCatching("placerec submit", [&] { return RunSubmit(*args); }); });
}

}  // namespace placerec::cli
