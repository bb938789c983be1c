// The full-SIFT baseline's half of placerec-bench-scale: a fresh SiftDatabase
// per size, filled with every photo's descriptors (fresh noise per scene),
// its FLANN index built by an untimed warm-up query, then the query sets.
// Sizes whose estimated peak memory exceeds --baseline-budget-gb are skipped
// (the report extrapolates them).
#pragma once

#include <map>
#include <vector>

#include "tests/bench/scale/scale_bench.h"
#include "tests/bench/scale/scenes.h"

namespace placerec::bench::scale {

// Fills rows[size] for every args.baseline_sizes; 0, or 1 after a message.
int RunBaseline(const BenchArgs& args, const std::vector<Photo>& photos, const QuerySet& q,
                std::map<int, Row>& rows);

}  // namespace placerec::bench::scale
