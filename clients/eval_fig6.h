// `placerec eval --fig6 PREFIX`: query time against database size for the
// range-tree database and the full-SIFT database, as in the paper's Fig. 6,
// written as PREFIX.csv and PREFIX.png.
#pragma once

#include <string>
#include <vector>

#include "clients/eval_inputs.h"
#include "core/segmentation/pipeline.h"
#include "core/places/place_database.h"
#include "core/places/sift_database.h"

namespace placerec::cli {

struct Fig6Request {
  std::string prefix;
  std::vector<int> sizes;  // database sizes in frames
  bool json = false;
  std::string sequence;    // for the JSON output
};

// The process exit code; failures are reported on stderr.
int RunFig6(const Fig6Request& request, const EvalInputs& in, const PipelineOptions& pipeline,
            const PlaceDatabaseOptions& ours, const SiftDatabaseOptions& sift);

}  // namespace placerec::cli
