// Command-line flags for the place database's options (Section III.B-C),
// shared by the subcommands that build a place database.
#pragma once

#include <CLI/CLI.hpp>

#include "core/places/place_database.h"

namespace placerec::cli {

struct DatabaseFlags {
  PlaceDatabaseOptions options;

  // Registers the flags on `command`.
  void Register(CLI::App& command);
  // Validates the options.
  Status Resolve() const { return options.Validate(); }
};

}  // namespace placerec::cli
