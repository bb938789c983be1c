#include "server/token_bucket.h"

#include <algorithm>

namespace placerec::server {

TokenBucket::TokenBucket(double rate, double burst, Clock::time_point now)
    : rate_(rate), burst_(burst), tokens_(burst), refilled_(now) {}

bool TokenBucket::Take(Clock::time_point now) {
  if (now > refilled_) {
    const double seconds = std::chrono::duration<double>(now - refilled_).count();
    tokens_ = std::min(burst_, tokens_ + seconds * rate_);
    refilled_ = now;
  }
  // The margin absorbs the rounding of many small refills (10 x 0.1 s is 0.99999... tokens at 1/s).
  constexpr double kMargin = 1e-9;
  if (tokens_ < 1.0 - kMargin) return false;
  tokens_ = std::max(0.0, tokens_ - 1.0);
  return true;
}

}  // namespace placerec::server
