// Our half of placerec-bench-scale: one PlaceDatabase grown through the
// sizes with hand-made decisions (Restore, every object an index object
// founding its own landmark: the worst case for query time), the query sets
// asked at each size (the stored descriptors in anonymous memory, or with
// --descriptor-dir in a file mapping), and with --breakdown a shadow LandmarkIndex holding the
// same landmarks, to see where a query spends its time before step 5.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/places/landmark_index.h"
#include "core/status.h"

#include "tests/bench/scale/scale_bench.h"
#include "tests/bench/scale/scenes.h"

namespace placerec::bench::scale {

// Sets `index` to the named search inside the SIFT-count window: "scan", or
// "buckets-rR" / "buckets-rRxS" (the bucket search, R rows a band, bands cut
// from S sketches of 32 entries; S = 1 when left out).
Status ApplySearch(const std::string& name, LandmarkIndexOptions& index);

// Fills rows[size] for every args.sizes with the named search; 0, or 1 after a message.
int RunOurs(const BenchArgs& args, const std::string& search, const std::vector<Photo>& photos, const QuerySet& q,
            std::map<int, Row>& rows);

}  // namespace placerec::bench::scale
