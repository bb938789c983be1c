// Command-line flags for the pipeline's most-used options, shared by the
// subcommands that run the pipeline offline.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/segmentation/pipeline.h"

namespace placerec::cli {

struct PipelineFlags {
  std::string random_walk_mode = "superpixel";  // superpixel | pixel
  std::string superpixel_method = "fh";         // fh | fh-opencv | slic
  std::string saliency_selection = "budget";    // budget | threshold
  PipelineOptions options;

  // Registers the flags on `command`.
  void Register(CLI::App& command);
  // Applies the string flags to `options` and validates them.
  Status Resolve();
};

}  // namespace placerec::cli
