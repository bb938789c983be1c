// What placerec-bench-scale prints: the median query times and memory of
// both databases by size, their answers, where ours spends a query, the
// baseline's builds, the extrapolation of the sizes the baseline did not
// reach, the goals, and with --csv one line per size.
#pragma once

#include <map>

#include "tests/bench/scale/scale_bench.h"
#include "tests/bench/scale/scenes.h"

namespace placerec::bench::scale {

// photo_*: the photos' mean salient objects, object descriptors and full
// SIFT descriptors. 0, or 1 when the CSV could not be written.
int Report(const BenchArgs& args, const std::map<int, Row>& rows, const QuerySet& q, double photo_objects,
           double photo_kept, double photo_full);

}  // namespace placerec::bench::scale
