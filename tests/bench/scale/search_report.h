// The searches inside the SIFT-count window side by side (--searches): per
// search and size, the query times (median and 99th percentile), the
// answers, what a query object's search read, memory per scene and the fill
// (rebuild) time; then each search's growth from its smallest size to its
// largest.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tests/bench/scale/scale_bench.h"

namespace placerec::bench::scale {

// rows_by_search[search][size], searches in the order given.
void ReportSearches(const std::vector<std::string>& searches,
                    const std::map<std::string, std::map<int, Row>>& rows_by_search, int queries);

}  // namespace placerec::bench::scale
