// The command line of placerec-load and what it resolves to.
//
//   LoadOptions options;
//   options.Register(app);
//   app.parse(argc, argv);
//   if (Status s = options.Validate(); !s.ok()) ...   // usage error
//
// Thread-compatible value type.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>

#include "clients/grpc_client.h"
#include "core/status.h"

namespace placerec::cli::load {

// The longest run placerec-load agrees to: a load test is always bounded.
inline constexpr double kMaxDurationS = 3600.0;

struct LoadOptions {
  ConnectionFlags connection;
  std::string sequence;     // its frames' images, read once, sent round and round
  int robots = 1;           // simulated robots load-0 .. load-(N-1), one stream (or thread) each
  double rate = 0.0;        // frames per second per robot (open loop); 0: as fast as answered (closed loop)
  double duration_s = 0.0;  // run time; 0: until `frames` (then capped at kMaxDurationS)
  long frames = 0;          // frames per robot; 0: until `duration_s`
  int window = 0;           // frames sent and unanswered per robot; 0: 1 closed loop, no limit open loop
  bool unary = false;       // SubmitImage calls instead of StreamFrames

  void Register(CLI::App& app);
  // Usage errors: neither --duration nor --frames, --window with --unary.
  Status Validate() const;

  bool open_loop() const { return rate > 0; }
  // The window in force (see `window`); 0 means no limit.
  int effective_window() const { return window > 0 ? window : (open_loop() ? 0 : 1); }
  std::chrono::steady_clock::duration run_limit() const;
};

}  // namespace placerec::cli::load
