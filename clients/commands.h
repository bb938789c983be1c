// The placerec subcommands. Each Add*Command registers its CLI11 subcommand
// and the callback that runs it; the callback stores the process exit code.
#pragma once

#include <CLI/CLI.hpp>

namespace placerec::cli {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the work failed (bad input, I/O)
inline constexpr int kExitUsage = 2;    // the command line was wrong

// Offline: the pipeline and the place database on local files.
void AddSegmentCommand(CLI::App& app, int& exit_code);
void AddEvalCommand(CLI::App& app, int& exit_code);

// Networked: a placerec-server (clients/grpc_client.h has their shared flags).
void AddSubmitCommand(CLI::App& app, int& exit_code);
void AddQueryCommand(CLI::App& app, int& exit_code);
void AddLoopsCommand(CLI::App& app, int& exit_code);
void AddStatsCommand(CLI::App& app, int& exit_code);
void AddSceneCommand(CLI::App& app, int& exit_code);
void AddForgetCommand(CLI::App& app, int& exit_code);
void AddShowLoopCommand(CLI::App& app, int& exit_code);
void AddHealthCommand(CLI::App& app, int& exit_code);

}  // namespace placerec::cli
