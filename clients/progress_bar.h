// A one-line progress bar on stderr for long offline runs:
//
//   ProgressBar bar("frames", frames.size());
//   for (...) { ...; bar.Update(done); }
//   bar.Finish();
//
// It draws only when stderr is a terminal, so logs, pipes and CI output stay
// free of carriage returns; stdout (the results) is never touched.
// Thread-compatible.
#pragma once

#include <chrono>
#include <string>

namespace placerec::cli {

class ProgressBar {
 public:
  ProgressBar(std::string label, long total);
  ~ProgressBar();  // finishes the line if Finish was not called
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // Redraws with `done` of `total` finished (at most ~10 times a second,
  // always on the last step).
  void Update(long done);
  // Ends the line so later stderr output starts on a fresh one.
  void Finish();

  bool active() const { return active_; }

 private:
  void Draw(long done);

  using Clock = std::chrono::steady_clock;
  std::string label_;
  long total_;
  bool active_;             // stderr is a terminal and the bar is not finished
  bool drawn_ = false;      // something is on the line
  Clock::time_point start_;
  Clock::time_point last_draw_;
};

// "1:05", "12:00:07": a duration in seconds for humans.
std::string FormatDuration(double seconds);

}  // namespace placerec::cli
