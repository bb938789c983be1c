#include "clients/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace placerec::cli {
namespace {

constexpr int kBarWidth = 30;
constexpr auto kMinRedraw = std::chrono::milliseconds(100);

}  // namespace

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char text[32];
  if (s >= 3600) {
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  }
  return text;
}

ProgressBar::ProgressBar(std::string label, long total)
    : label_(std::move(label)),
      total_(std::max(total, 0L)),
      active_(isatty(STDERR_FILENO) == 1),
      start_(Clock::now()),
      last_draw_(start_) {
  if (active_) Draw(0);
}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(long done) {
  if (!active_) return;
  const Clock::time_point now = Clock::now();
  if (done < total_ && now - last_draw_ < kMinRedraw) return;
  last_draw_ = now;
  Draw(done);
}

void ProgressBar::Finish() {
  if (!active_) return;
  active_ = false;
  if (drawn_) std::fputc('\n', stderr);
  std::fflush(stderr);
}

void ProgressBar::Draw(long done) {
  done = std::clamp(done, 0L, total_);
  const double fraction = total_ > 0 ? static_cast<double>(done) / total_ : 1.0;
  const int filled = static_cast<int>(fraction * kBarWidth);
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  // The ETA assumes the remaining steps take as long as the finished ones on
  // average; with nothing finished there is nothing to go on.
  const std::string eta = done > 0 ? FormatDuration(elapsed / done * (total_ - done)) : "?";
  const std::string bar = std::string(filled, '#') + std::string(kBarWidth - filled, '-');
  // \r returns to the start of the line; \033[K clears what a longer
  // previous draw left behind.
  std::fprintf(stderr, "\r%s [%s] %ld/%ld %3.0f%% ETA %s\033[K", label_.c_str(), bar.c_str(), done,
               total_, 100.0 * fraction, eta.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace placerec::cli
