// The two steps of a shutdown that the frame processor and the extraction
// pool share: wait for the admitted work until a deadline, then join.
#pragma once

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace placerec::server {

// Under `lock` (the mutex guarding in_flight): waits until in_flight is 0
// or `deadline` passes. False, logged, when work is still in flight then.
inline bool WaitForIdle(std::unique_lock<std::mutex>& lock, std::condition_variable& idle,
                        std::chrono::steady_clock::time_point deadline, const int& in_flight) {
  if (idle.wait_until(lock, deadline, [&] { return in_flight == 0; })) return true;
  spdlog::warn("shutdown: {} frames still in flight at the deadline; failing them", in_flight);
  return false;
}

inline void JoinAll(std::vector<std::thread>& threads) {
  for (std::thread& thread : threads) {
    if (thread.joinable()) thread.join();
  }
}

}  // namespace placerec::server
