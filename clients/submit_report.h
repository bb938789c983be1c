// What `placerec submit` prints: one outcome per frame (a JSON line with
// --json; a line per loop and per failure for people), a progress bar on a
// terminal, and the totals at the end.
//
//   SubmitReport report(/*json=*/true, frames.size());
//   report.Answered("r1", "images/0005.jpg", frame_result);   // from any thread
//   report.Failed("r1", "images/0006.jpg", "LOCAL", "cannot read ...");
//   report.Finish(robots);
//   return report.failed() > 0 ? kExitFailure : kExitOk;
//
// Thread-safe: the robots' streams report from gRPC's threads at once.
#pragma once

#include <mutex>
#include <string>

#include "clients/progress_bar.h"
#include "placerec/v1/placerec.pb.h"

namespace placerec::cli {

class SubmitReport {
 public:
  SubmitReport(bool json, long total_frames);

  // The server's answer for one frame: its result, or its error.
  void Answered(const std::string& robot, const std::string& path, const placerec::v1::FrameResult& answer);
  // A frame that failed on the client (an unreadable file).
  void Failed(const std::string& robot, const std::string& path, const std::string& code,
              const std::string& message);
  // A frame left without an answer when its stream ended: counted, a JSON
  // line with --json, and otherwise only summed up by StreamFailed.
  void Unanswered(const std::string& robot, const std::string& path, const std::string& code,
                  const std::string& message);
  // A whole stream's failure, one line on stderr:
  //   placerec: cannot reach server ADDR: ... (robot r1: 30 frames without an answer)
  void StreamFailed(const std::string& robot, const std::string& description, long unanswered);
  // Ends the progress bar and prints the totals (on stderr with --json, so
  // stdout holds only the per-frame lines).
  void Finish(long robots);

  long failed() const;

 private:
  void PrintResult(const std::string& robot, const std::string& path,
                   const placerec::v1::SubmitImageResponse& result);
  void PrintFailure(const std::string& robot, const std::string& path, const std::string& code,
                    const std::string& message);
  void Done();
  void ClearBarLine();

  const bool json_;
  mutable std::mutex mu_;
  // Guarded by mu_:
  ProgressBar bar_;
  long done_ = 0;
  long stored_ = 0;
  long rehearsed_ = 0;  // answered without a new scene: each strengthened a stored one
  long new_places_ = 0;
  long loop_frames_ = 0;  // frames that closed at least one loop
  long loops_ = 0;
  long failed_ = 0;
};

}  // namespace placerec::cli
