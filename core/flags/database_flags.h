// Command-line flags for the place database's options (Section III.B-C),
// shared by the subcommands that build a place database.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/places/place_database.h"

namespace placerec::cli {

struct DatabaseFlags {
  PlaceDatabaseOptions options;
  std::string geometry_model = "homography";  // homography | fundamental
  std::string sketch_search = "scan";        // scan | buckets (LandmarkIndexOptions::search's default)
  std::string temporal_support = "scaled";   // scaled | added (TemporalOptions::combination)

  // Registers the flags on `command`.
  void Register(CLI::App& command);
  // Applies the string flags to `options` and validates them.
  Status Resolve();
};

}  // namespace placerec::cli
