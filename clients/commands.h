// The placerec subcommands. Each Add*Command registers its CLI11 subcommand
// and the callback that runs it; the callback stores the process exit code.
#pragma once

#include <CLI/CLI.hpp>

namespace placerec::cli {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the work failed (bad input, I/O)
inline constexpr int kExitUsage = 2;    // the command line was wrong

void AddSegmentCommand(CLI::App& app, int& exit_code);
void AddEvalCommand(CLI::App& app, int& exit_code);

}  // namespace placerec::cli
