// A token bucket: the frames-a-second cap of one robot (--max-robot-rate).
//
//   TokenBucket bucket(10.0, 10.0, Clock::now());  // 10 a second, at most 10 at once
//   if (!bucket.Take(Clock::now())) ...           // over the rate: refuse this one
//
// Thread-compatible: the frame processor calls it under its mutex. Time is
// passed in, so tests need no clock.
#pragma once

#include <chrono>

namespace placerec::server {

class TokenBucket {
 public:
  using Clock = std::chrono::steady_clock;

  // rate > 0 tokens a second; burst >= 1 tokens at most, which it starts full with.
  TokenBucket(double rate, double burst, Clock::time_point now);

  // Refills at `rate` since the last call (up to `burst`), then takes one
  // token: false, and nothing taken, when less than one is left.
  bool Take(Clock::time_point now);

 private:
  double rate_;
  double burst_;
  double tokens_;
  Clock::time_point refilled_;
};

}  // namespace placerec::server
