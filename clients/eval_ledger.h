// The recall ledger of `placerec eval --explain`: for every query frame that
// has a loop in the ground truth, the first stage at which its best true
// match was lost (the furthest any of its true partners got through steps
// 4-5), or that it was found. The counts add up to the loop frames.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "clients/eval_detectors.h"
#include "clients/json_writer.h"
#include "core/evaluation.h"

namespace placerec::cli {

// The ledger's last two rows, beyond the place database's own stages.
inline constexpr const char* kLedgerOutranked = "reported, below the 100%-precision threshold";
inline constexpr const char* kLedgerFound = "found at 100% precision";

struct LedgerRow {
  int query_index = 0;
  int partner_index = -1;  // the true partner that got furthest
  std::string stage;
};

// How many of two frames' correspondences (every SIFT descriptor of each,
// Lowe's ratio test, verified by a RANSAC homography) have their ends in
// salient objects.
struct CorrespondenceShare {
  long pairs = 0;            // frame pairs measured
  long correspondences = 0;  // verified correspondences over them
  long both_salient = 0;     // both ends in salient objects
  long stored_salient = 0;   // the earlier (stored) end in a salient object
};

struct Ledger {
  std::vector<LedgerRow> rows;          // one per loop frame, in sequence order
  std::map<std::string, int> counts;    // stage -> loop frames
  CorrespondenceShare share;
};

// The earlier frames each frame truly closes a loop on (GT loop pairs).
std::map<int, std::vector<int>> TruePartners(const LoopEvaluator& evaluator);

// Builds the ledger from ours' traces and detections; `full_precision` is
// ours' recall-at-100%-precision point (what "found" means).
Ledger BuildLedger(const std::vector<FrameTrace>& traces, const std::vector<Detection>& detections,
                   const LoopEvaluator& evaluator, const FullPrecisionPoint& full_precision);

// Verified correspondences of a query frame with its partner, counted into `share`.
void CountCorrespondences(const SceneDescription& query, const SceneDescription& partner,
                          CorrespondenceShare& share);

void PrintLedger(const Ledger& ledger);
void WriteLedgerJson(JsonWriter& json, const Ledger& ledger);

}  // namespace placerec::cli
