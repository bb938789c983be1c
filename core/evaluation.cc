#include "core/evaluation.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>

namespace placerec {
namespace {

std::pair<int, int> Key(int a, int b) { return {std::min(a, b), std::max(a, b)}; }

PairSet Renumbered(const PairSet& pairs, const std::unordered_map<int, int>& new_index) {
  PairSet renumbered;
  for (const auto& [a, b] : pairs) renumbered.insert(Key(new_index.at(a), new_index.at(b)));
  return renumbered;
}

}  // namespace

std::optional<GroundTruth> ShuffleFrames(std::vector<SequenceFrame>& frames, const std::optional<GroundTruth>& truth,
                                         unsigned seed) {
  std::vector<double> times;
  for (const SequenceFrame& f : frames) times.push_back(f.time);
  std::sort(times.begin(), times.end());
  std::mt19937 random(seed);
  std::shuffle(frames.begin(), frames.end(), random);
  std::unordered_map<int, int> new_index;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    new_index[frames[i].index] = static_cast<int>(i);
    frames[i].index = static_cast<int>(i);
    frames[i].time = times[i];
  }
  if (!truth) return std::nullopt;
  return GroundTruth{Renumbered(truth->loops, new_index), Renumbered(truth->ignored, new_index)};
}

bool IsLoopPair(const SequenceFrame& m, const SequenceFrame& q, double min_time_gap_s) {
  if (m.index >= q.index) return false;
  if (m.robot != q.robot) return true;
  return std::abs(q.time - m.time) >= min_time_gap_s;
}

DetectionOutcome Classify(const Detection& detection, const GroundTruth& truth) {
  const std::pair<int, int> key = Key(detection.query_index, detection.matched_index);
  // A pair in both files is a GT pair: the README defines ambiguous pairs as
  // those not in gt_pairs.txt, so the GT file wins any overlap.
  if (truth.loops.contains(key)) return DetectionOutcome::kTrue;
  if (truth.ignored.contains(key)) return DetectionOutcome::kIgnored;
  return DetectionOutcome::kFalse;
}

Status CheckPairsInSequence(const PairSet& pairs, std::span<const SequenceFrame> frames) {
  std::unordered_map<int, bool> known;
  for (const SequenceFrame& f : frames) known[f.index] = true;
  for (const auto& [a, b] : pairs) {
    for (int index : {a, b}) {
      if (!known.contains(index)) {
        return InvalidArgumentError("pair " + std::to_string(a) + " " + std::to_string(b) +
                                    ": frame " + std::to_string(index) + " is not in the sequence");
      }
    }
  }
  return Status::Ok();
}

FullPrecisionPoint FullPrecisionOnCurve(std::span<const LoopMetrics> curve) {
  FullPrecisionPoint best;
  for (const LoopMetrics& m : curve) {
    // Precision is exactly 1 when nothing false was counted (ignored
    // detections do not count); ">=" keeps the lowest threshold on ties.
    if (m.false_detections == 0 && (!best.reached || m.recall >= best.recall)) {
      best = FullPrecisionPoint{true, m.threshold, m.recall, m.pair_recall};
    }
  }
  return best;
}

LoopEvaluator::LoopEvaluator(std::span<const SequenceFrame> frames, GroundTruth truth,
                             double min_time_gap_s)
    : truth_(std::move(truth)) {
  std::unordered_map<int, const SequenceFrame*> by_index;
  for (const SequenceFrame& f : frames) by_index[f.index] = &f;
  for (const auto& [a, b] : truth_.loops) {
    const auto m = by_index.find(a);
    const auto q = by_index.find(b);
    if (m == by_index.end() || q == by_index.end()) continue;
    if (!IsLoopPair(*m->second, *q->second, min_time_gap_s)) continue;
    loop_pairs_.insert({a, b});
    loop_frame_slot_.try_emplace(b, static_cast<int>(loop_frame_slot_.size()));
  }
}

void LoopEvaluator::Count(const Detection& d, LoopMetrics& m, std::vector<bool>& frame_seen,
                          PairSet& pairs_seen) const {
  ++m.detections;
  switch (Classify(d, truth_)) {
    case DetectionOutcome::kIgnored: ++m.ignored_detections; return;
    case DetectionOutcome::kFalse: ++m.false_detections; return;
    case DetectionOutcome::kTrue: ++m.true_detections; break;
  }
  // Recall asks only about loop frames and loop pairs: a true detection of a
  // GT pair too close in time is right, but was never asked for.
  const std::pair<int, int> key = Key(d.query_index, d.matched_index);
  if (loop_pairs_.contains(key) && pairs_seen.insert(key).second) ++m.loop_pairs_detected;
  const auto slot = loop_frame_slot_.find(d.query_index);
  if (slot != loop_frame_slot_.end() && !frame_seen[slot->second]) {
    frame_seen[slot->second] = true;
    ++m.loop_frames_detected;
  }
}

void LoopEvaluator::FinishRates(LoopMetrics& m) {
  const int judged = m.true_detections + m.false_detections;
  m.precision = judged > 0 ? static_cast<double>(m.true_detections) / judged : 1.0;
  m.recall = m.loop_frames > 0 ? static_cast<double>(m.loop_frames_detected) / m.loop_frames : 0.0;
  m.pair_recall = m.loop_pairs > 0 ? static_cast<double>(m.loop_pairs_detected) / m.loop_pairs : 0.0;
}

LoopMetrics LoopEvaluator::NoneCounted(double threshold) const {
  LoopMetrics m;
  m.threshold = threshold;
  m.loop_frames = static_cast<int>(loop_frame_slot_.size());
  m.loop_pairs = static_cast<int>(loop_pairs_.size());
  return m;
}

LoopMetrics LoopEvaluator::Evaluate(std::span<const Detection> detections, double threshold) const {
  LoopMetrics m = NoneCounted(threshold);
  std::vector<bool> frame_seen(loop_frame_slot_.size(), false);
  PairSet pairs_seen;
  for (const Detection& d : detections) {
    if (d.score >= threshold) Count(d, m, frame_seen, pairs_seen);
  }
  FinishRates(m);
  return m;
}

std::vector<LoopMetrics> LoopEvaluator::PrecisionRecallCurve(std::span<const Detection> detections) const {
  // Lowering the threshold only adds detections, so one pass in descending
  // score order visits every distinct-score threshold's counts; the metrics
  // after each group of equal scores are those of that threshold.
  std::vector<Detection> sorted(detections.begin(), detections.end());
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const Detection& a, const Detection& b) { return a.score > b.score; });
  LoopMetrics m = NoneCounted(0.0);
  std::vector<bool> frame_seen(loop_frame_slot_.size(), false);
  PairSet pairs_seen;
  std::vector<LoopMetrics> curve;
  for (std::size_t i = 0; i < sorted.size();) {
    m.threshold = sorted[i].score;
    for (; i < sorted.size() && sorted[i].score == m.threshold; ++i) {
      Count(sorted[i], m, frame_seen, pairs_seen);
    }
    FinishRates(m);
    curve.push_back(m);
  }
  return curve;
}

FullPrecisionPoint LoopEvaluator::RecallAtFullPrecision(std::span<const Detection> detections) const {
  return FullPrecisionOnCurve(PrecisionRecallCurve(detections));
}

}  // namespace placerec
