// SIGINT and SIGTERM as a flag, for commands that stop cleanly on Ctrl-C
// (`placerec loops --follow`, `placerec-load`) instead of dying mid-line.
//
//   CatchInterrupts();
//   while (!Interrupted()) { ... }
//
// Thread-safe: the flag is a lock-free atomic, set from the signal handler.
#pragma once

#include <chrono>

namespace placerec::cli {

// Installs the handlers; from then on SIGINT/SIGTERM only set the flag.
void CatchInterrupts();

// True once SIGINT or SIGTERM arrived after CatchInterrupts.
bool Interrupted();

// Sleeps for `duration`, waking early (true) when interrupted.
bool SleepUnlessInterrupted(std::chrono::steady_clock::duration duration);

}  // namespace placerec::cli
