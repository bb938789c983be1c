// What placerec-load counts, per robot and in total, and the percentiles of
// the accepted frames' latencies.
//
//   RobotTally total;
//   for (const RobotTally& robot : robots) total.Merge(robot);
//   LatencySummary latency = Summarize(total.latency_ms);
//
// Thread-compatible value types (a robot's tally is filled by its own
// thread and, under the robot's lock, by the answer callback).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace placerec::cli::load {

struct RobotTally {
  long due = 0;       // frames the schedule (open loop) or the loop (closed loop) wanted to send
  long sent = 0;      // frames handed to gRPC
  long accepted = 0;  // answered with a result: stored
  std::map<std::string, long> answers;  // per answer: "OK", or the FrameError / call status code
  // Frames due but not sent, so never seen by the server:
  long dropped_flow_control = 0;  // stream: the previous frame's write was still held by flow control
  long dropped_window = 0;        // stream: --window frames were already waiting for their answer
  long dropped_busy = 0;          // unary: the previous call was still running at the frame's slot
  long unanswered = 0;            // sent, but the call ended before their answer came
  std::map<std::string, long> stream_errors;  // per stream (or unary call) that ended in an error: its code
  std::vector<double> latency_ms;             // of the accepted frames, from send to answer

  void Merge(const RobotTally& other);
  long dropped() const { return dropped_flow_control + dropped_window + dropped_busy; }
  long answered() const;
};

struct LatencySummary {
  double p50 = 0, p95 = 0, p99 = 0, max = 0;  // ms; all 0 with no sample
};

// Nearest-rank percentiles.
LatencySummary Summarize(std::vector<double> samples_ms);

}  // namespace placerec::cli::load
