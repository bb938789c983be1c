#include "clients/submit_report.h"

#include <cstdio>
#include <iostream>

#include "clients/grpc_client.h"
#include "clients/json_writer.h"
#include "clients/proto_output.h"

namespace placerec::cli {

SubmitReport::SubmitReport(bool json, long total_frames) : json_(json), bar_("submit", total_frames) {}

void SubmitReport::Answered(const std::string& robot, const std::string& path,
                            const placerec::v1::FrameResult& answer) {
  if (answer.has_error()) {
    Failed(robot, path, GrpcCodeName(answer.error().code()), answer.error().message());
    return;
  }
  std::lock_guard lock(mu_);
  const placerec::v1::SubmitImageResponse& result = answer.result();
  ++(result.rehearsed() ? rehearsed_ : stored_);
  new_places_ += result.new_place() ? 1 : 0;
  loop_frames_ += result.loops_size() > 0 ? 1 : 0;
  loops_ += result.loops_size();
  PrintResult(robot, path, result);
  Done();
}

void SubmitReport::Failed(const std::string& robot, const std::string& path, const std::string& code,
                          const std::string& message) {
  std::lock_guard lock(mu_);
  ++failed_;
  PrintFailure(robot, path, code, message);
  Done();
}

void SubmitReport::Unanswered(const std::string& robot, const std::string& path, const std::string& code,
                              const std::string& message) {
  std::lock_guard lock(mu_);
  ++failed_;
  if (json_) PrintFailure(robot, path, code, message);
  Done();
}

void SubmitReport::StreamFailed(const std::string& robot, const std::string& description, long unanswered) {
  std::lock_guard lock(mu_);
  ClearBarLine();
  std::cerr << "placerec: " << description << " (robot " << SanitizeForTerminal(robot, 64) << ": "
            << unanswered << " frame" << (unanswered == 1 ? "" : "s") << " without an answer)" << std::endl;
}

void SubmitReport::Finish(long robots) {
  std::lock_guard lock(mu_);
  bar_.Finish();
  std::FILE* out = json_ ? stderr : stdout;
  std::fprintf(out,
               "submitted %ld frames for %ld robot%s: %ld stored, %ld rehearsed into a stored scene (%ld new "
               "places, %ld closing %ld loops), %ld failed\n",
               done_, robots, robots == 1 ? "" : "s", stored_, rehearsed_, new_places_, loop_frames_, loops_,
               failed_);
  std::fflush(out);
}

long SubmitReport::failed() const {
  std::lock_guard lock(mu_);
  return failed_;
}

void SubmitReport::PrintResult(const std::string& robot, const std::string& path,
                               const placerec::v1::SubmitImageResponse& result) {
  if (json_) {
    JsonWriter json;
    json.BeginObject();
    json.Key("input").String(path).Key("robot_id").String(robot);
    json.Key("scene_id").Integer(result.scene_id()).Key("rehearsed").Bool(result.rehearsed());
    json.Key("new_place").Bool(result.new_place());
    json.Key("loops").BeginArray();
    for (const placerec::v1::LoopMatch& loop : result.loops()) WriteLoopMatch(json, loop);
    json.EndArray();
    json.Key("total_ms").Number(result.timings().total_ms());
    json.EndObject();
    std::cout << json.str() << std::endl;
    return;
  }
  if (result.loops_size() > 0) ClearBarLine();
  for (const placerec::v1::LoopMatch& loop : result.loops()) {
    std::cout << path << ": scene " << result.scene_id() << " (" << SanitizeForTerminal(robot, 64)
              << ") closes a loop with " << DescribeLoopMatch(loop) << std::endl;
  }
}

void SubmitReport::PrintFailure(const std::string& robot, const std::string& path, const std::string& code,
                                const std::string& message) {
  if (json_) {
    JsonWriter json;
    json.BeginObject();
    json.Key("input").String(path).Key("robot_id").String(robot);
    json.Key("error").BeginObject().Key("code").String(code).Key("message").String(message).EndObject();
    json.EndObject();
    std::cout << json.str() << std::endl;
    return;
  }
  ClearBarLine();
  std::cerr << "placerec submit: " << path << ": " << code << ": " << SanitizeForTerminal(message)
            << std::endl;
}

void SubmitReport::Done() { bar_.Update(++done_); }

// The bar sits on stderr without a newline; clear it before another line is
// written to the same terminal (it is redrawn on the next update).
void SubmitReport::ClearBarLine() {
  if (bar_.active()) std::fputs("\r\033[K", stderr);
}

}  // namespace placerec::cli
