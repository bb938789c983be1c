// placerec: the command-line program. Offline subcommands run the core
// pipeline on local files, networked ones talk to a placerec-server; every
// subcommand has --help.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "clients/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"placerec: object-based place recognition and loop closing"};
  app.require_subcommand(1);
  int exit_code = placerec::cli::kExitOk;
  placerec::cli::AddSegmentCommand(app, exit_code);
  placerec::cli::AddEvalCommand(app, exit_code);
  placerec::cli::AddSubmitCommand(app, exit_code);
  placerec::cli::AddQueryCommand(app, exit_code);
  placerec::cli::AddLoopsCommand(app, exit_code);
  placerec::cli::AddStatsCommand(app, exit_code);
  placerec::cli::AddSceneCommand(app, exit_code);
  placerec::cli::AddForgetCommand(app, exit_code);
  placerec::cli::AddShowLoopCommand(app, exit_code);
  placerec::cli::AddHealthCommand(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return placerec::cli::kExitUsage;
  }
  return exit_code;
}
