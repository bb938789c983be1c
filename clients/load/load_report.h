// What placerec-load prints at the end: the rates, latencies and counts of
// the whole run, with the server's GetStats before and after it; text for
// people or one JSON object.
//
// Thread-compatible.
#pragma once

#include <optional>

#include "clients/load/load_options.h"
#include "clients/load/load_tally.h"
#include "placerec/v1/placerec.pb.h"

namespace placerec::cli::load {

struct LoadResult {
  const LoadOptions& options;
  long images = 0;       // distinct images sent round and round
  double elapsed_s = 0;  // from the common start to the last robot's end
  RobotTally total;      // every robot's tally merged
  placerec::v1::GetStatsResponse before;
  std::optional<placerec::v1::GetStatsResponse> after;  // none when the call failed
};

void PrintText(const LoadResult& result);
void PrintJson(const LoadResult& result);

}  // namespace placerec::cli::load
