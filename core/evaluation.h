// Loop-detection accuracy against the shared data's ground truth
// (../shared/data/README.md): which reported loops are true, false or
// ignored, precision, recall and recall at 100% precision.
//
//   LoopEvaluator eval(frames, GroundTruth{gt_pairs, ambiguous_pairs}, min_time_gap_s);
//   LoopMetrics m = eval.Evaluate(detections);            // every detection
//   FullPrecisionPoint p = eval.RecallAtFullPrecision(detections);
//   std::vector<LoopMetrics> curve = eval.PrecisionRecallCurve(detections);
//
// A detection (q, m, score) is true when {m, q} is a GT pair, ignored when it
// is an ambiguous pair (and not a GT pair), false otherwise. Recall counts
// only what a loop detector is asked to find: GT pairs that are loops by
// IsLoopPair. Thread-compatible (const methods are safe to share).
#pragma once

#include <limits>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/sequence.h"
#include "core/status.h"

namespace placerec {

// One reported loop, in sequence indices: frame query_index was recognised
// as the place of the earlier frame matched_index. score must not be NaN.
struct Detection {
  int query_index = 0;
  int matched_index = 0;
  double score = 0.0;
};

struct GroundTruth {
  PairSet loops;    // gt_pairs.txt: the same place
  PairSet ignored;  // ambiguous_pairs.txt: a detection counts neither way
};

// The frames in another order, drawn from `seed` (the same seed, the same
// order): photos of unrelated places one after another, as a fleet's
// photos may come, not a walk (`placerec eval --shuffle`). Each frame is
// renumbered by its new place in the sequence and takes the capture time
// that place had, so every robot's times still increase; the returned
// ground truth is `truth` renumbered with it.
std::optional<GroundTruth> ShuffleFrames(std::vector<SequenceFrame>& frames, const std::optional<GroundTruth>& truth,
                                         unsigned seed);

// The data README's definition of a loop, the one place it is written down:
// frame q may close a loop on m when m comes earlier (a smaller index) and
// was taken by another robot, or by the same robot at least min_time_gap_s
// apart (a robot's consecutive frames overlap trivially).
bool IsLoopPair(const SequenceFrame& m, const SequenceFrame& q, double min_time_gap_s);

enum class DetectionOutcome { kTrue, kFalse, kIgnored };
DetectionOutcome Classify(const Detection& detection, const GroundTruth& truth);

// OK when every index of `pairs` is a frame of the sequence; else
// InvalidArgument naming the first pair that is not (a GT file for another
// sequence would otherwise silently score every detection false).
Status CheckPairsInSequence(const PairSet& pairs, std::span<const SequenceFrame> frames);

struct LoopMetrics {
  double threshold = 0.0;   // detections with score >= this were counted
  int detections = 0;       // true + false + ignored
  int true_detections = 0;
  int false_detections = 0;
  int ignored_detections = 0;
  double precision = 1.0;   // true / (true + false); 1 when both are 0
  int loop_frames = 0;           // query frames q with a GT loop pair (m, q)
  int loop_frames_detected = 0;  // of those, with at least one true detection
  double recall = 0.0;           // loop_frames_detected / loop_frames; 0 when no loop frames
  int loop_pairs = 0;            // GT pairs that are loops
  int loop_pairs_detected = 0;   // of those, detected (either way round)
  double pair_recall = 0.0;      // loop_pairs_detected / loop_pairs; 0 when no loop pairs
};

// The best recall among score thresholds at which precision is 1.
struct FullPrecisionPoint {
  bool reached = false;      // some threshold counts no false detection (precision 1)
  double threshold = 0.0;    // the lowest such threshold (the highest recall), when reached
  double recall = 0.0;       // frame recall there; 0 when not reached
  double pair_recall = 0.0;  // pair recall there
};

// The best recall at precision 1 on a curve as PrecisionRecallCurve gives it
// (thresholds descending): the lowest threshold that counts no false
// detection; not reached when every point counts one (or there are none).
FullPrecisionPoint FullPrecisionOnCurve(std::span<const LoopMetrics> curve);

class LoopEvaluator {
 public:
  // Pair indices that are not frames of the sequence are never loops.
  LoopEvaluator(std::span<const SequenceFrame> frames, GroundTruth truth, double min_time_gap_s);

  // Counts the detections whose score is at least threshold.
  LoopMetrics Evaluate(std::span<const Detection> detections,
                       double threshold = -std::numeric_limits<double>::infinity()) const;

  // One LoopMetrics per distinct detection score, highest first: the i-th is
  // Evaluate(detections, its threshold). Empty when there are no detections.
  std::vector<LoopMetrics> PrecisionRecallCurve(std::span<const Detection> detections) const;

  // FullPrecisionOnCurve of PrecisionRecallCurve(detections).
  FullPrecisionPoint RecallAtFullPrecision(std::span<const Detection> detections) const;

  const GroundTruth& truth() const { return truth_; }
  const PairSet& loop_pairs() const { return loop_pairs_; }

 private:
  // Nothing counted yet: the loop frame and loop pair totals at threshold.
  LoopMetrics NoneCounted(double threshold) const;
  // Adds one counted detection to m, tracking what it detected.
  void Count(const Detection& d, LoopMetrics& m, std::vector<bool>& frame_seen,
             PairSet& pairs_seen) const;
  static void FinishRates(LoopMetrics& m);

  GroundTruth truth_;
  PairSet loop_pairs_;                          // GT pairs that pass IsLoopPair
  std::unordered_map<int, int> loop_frame_slot_;  // later frame of a loop pair -> 0..n-1
};

}  // namespace placerec
