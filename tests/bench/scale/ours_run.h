// Our half of placerec-bench-scale: one PlaceDatabase grown through the
// sizes with hand-made decisions (Restore, every object an index object
// founding its own landmark: the worst case for query time), the query sets
// asked at each size, and with --breakdown a shadow LandmarkIndex holding the
// same landmarks, to see where a query spends its time before step 5.
#pragma once

#include <map>
#include <vector>

#include "tests/bench/scale/scale_bench.h"
#include "tests/bench/scale/scenes.h"

namespace placerec::bench::scale {

// Fills rows[size] for every args.sizes; 0, or 1 after a message.
int RunOurs(const BenchArgs& args, const std::vector<Photo>& photos, const QuerySet& q, std::map<int, Row>& rows);

}  // namespace placerec::bench::scale
