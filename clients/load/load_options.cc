#include "clients/load/load_options.h"

namespace placerec::cli::load {

void LoadOptions::Register(CLI::App& app) {
  connection.Register(app);
  app.add_option("--sequence", sequence, "a sequence.txt whose images are sent (read once into memory)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--robots", robots, "simulated robots, 1-256 (ids load-0 ...)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--rate", rate,
                 "frames per second per robot, sent on schedule (open loop); without it each robot sends as "
                 "fast as it is answered (closed loop)")
      ->check(CLI::Range(0.001, 1000.0));
  app.add_option("--duration", duration_s, "seconds to run, at most 3600")
      ->check(CLI::Range(0.001, kMaxDurationS));
  app.add_option("--frames", frames, "frames per robot")->check(CLI::Range(1L, 10000000L));
  app.add_option(
         "--window", window,
         "frames sent and not yet answered per robot stream (default 1 closed loop, no limit open loop)")
      ->check(CLI::Range(1, 64));
  app.add_flag("--unary", unary, "one SubmitImage call per frame instead of a StreamFrames stream per robot");
}

Status LoadOptions::Validate() const {
  if (duration_s <= 0 && frames <= 0) {
    return InvalidArgumentError("give --duration S or --frames N (or both): a load test must be bounded");
  }
  if (unary && window > 0) {
    return InvalidArgumentError("--window applies to streams; --unary sends one call at a time per robot");
  }
  return Status::Ok();
}

std::chrono::steady_clock::duration LoadOptions::run_limit() const {
  const double seconds = duration_s > 0 ? duration_s : kMaxDurationS;
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(seconds));
}

}  // namespace placerec::cli::load
