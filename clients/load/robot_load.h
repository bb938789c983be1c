// One simulated robot of placerec-load: its frames (the sequence's images,
// round and round, capture times increasing) sent on a StreamFrames stream
// or as SubmitImage calls, open loop on a schedule or closed loop as fast as
// answered, counted in a RobotTally.
//
//   RobotRun run{.index = 0, .images = images, .start = start, .end = start + 60s};
//   RobotTally tally = RunStreamRobot(*stub, connection, options, run);
//
// Each call runs on its caller's thread (one thread per robot); the robots
// share only the stub and the connection, which are thread-safe.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "clients/grpc_client.h"
#include "clients/load/load_options.h"
#include "clients/load/load_tally.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli::load {

struct RobotRun {
  int index = 0;                                // the robot is load-<index>
  const std::vector<std::string>& images;       // encoded images, sent in turn
  std::chrono::steady_clock::time_point start;  // the common start of every robot
  std::chrono::steady_clock::time_point end;    // nothing is due at or after this
};

// One StreamFrames stream. Open loop: frame k is due at start + phase +
// k / rate (the robots' phases spread evenly over one interval); a frame
// that is due while the previous write is still held by flow control, or
// while --window frames wait for answers, is dropped and counted.
RobotTally RunStreamRobot(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                          const LoadOptions& options, const RobotRun& run);

// SubmitImage calls, one at a time (a robot's frames must stay in capture
// order). Open loop: the slots that pass while a call runs are dropped as
// "busy". A robot stops at UNAVAILABLE, UNAUTHENTICATED or PERMISSION_DENIED:
// there is nothing left to measure.
RobotTally RunUnaryRobot(placerec::v1::PlaceRecognition::Stub& stub, const Connection& server,
                         const LoadOptions& options, const RobotRun& run);

}  // namespace placerec::cli::load
