#include "clients/eval_ledger.h"

#include <algorithm>
#include <cstdio>

#include <opencv2/calib3d.hpp>

#include "core/places/object_matcher.h"

namespace placerec::cli {
namespace {

// The ledger's rows in the order of the algorithm, then the two outcomes.
std::vector<std::string> StageOrder() {
  std::vector<std::string> order;
  for (int s = 0; s < static_cast<int>(TraceStage::kReported); ++s) {
    order.push_back(TraceStageName(static_cast<TraceStage>(s)));
  }
  order.push_back(kLedgerOutranked);
  order.push_back(kLedgerFound);
  return order;
}

// The query frames with a true detection at or above the threshold.
std::map<int, bool> FoundFrames(const std::vector<Detection>& detections, const LoopEvaluator& evaluator,
                                const FullPrecisionPoint& full_precision) {
  std::map<int, bool> found;
  if (!full_precision.reached) return found;
  for (const Detection& d : detections) {
    if (d.score < full_precision.threshold) continue;
    if (evaluator.loop_pairs().contains({std::min(d.query_index, d.matched_index),
                                         std::max(d.query_index, d.matched_index)})) {
      found[d.query_index] = true;
    }
  }
  return found;
}

}  // namespace

std::map<int, std::vector<int>> TruePartners(const LoopEvaluator& evaluator) {
  std::map<int, std::vector<int>> partners;
  for (const auto& [m, q] : evaluator.loop_pairs()) partners[q].push_back(m);
  return partners;
}

Ledger BuildLedger(const std::vector<FrameTrace>& traces, const std::vector<Detection>& detections,
                   const LoopEvaluator& evaluator, const FullPrecisionPoint& full_precision) {
  Ledger ledger;
  for (const std::string& stage : StageOrder()) ledger.counts[stage] = 0;
  const std::map<int, bool> found = FoundFrames(detections, evaluator, full_precision);
  for (const FrameTrace& trace : traces) {
    LedgerRow row{trace.query_index, -1, TraceStageName(TraceStage::kNoObjects)};
    TraceStage furthest = TraceStage::kNoObjects;
    for (std::size_t i = 0; i < trace.stages.size(); ++i) {
      if (row.partner_index < 0 || trace.stages[i] > furthest) {
        furthest = trace.stages[i];
        row.partner_index = trace.partners[i];
      }
    }
    row.stage = found.contains(trace.query_index)  ? kLedgerFound
                : furthest == TraceStage::kReported ? kLedgerOutranked
                                                    : TraceStageName(furthest);
    ++ledger.counts[row.stage];
    ledger.rows.push_back(row);
  }
  return ledger;
}

void CountCorrespondences(const SceneDescription& query, const SceneDescription& partner,
                          CorrespondenceShare& share) {
  ++share.pairs;
  cv::Mat query_bytes, partner_bytes;
  query.descriptors.convertTo(query_bytes, CV_8U);
  partner.descriptors.convertTo(partner_bytes, CV_8U);
  const std::vector<cv::DMatch> matches = RatioTestMatches(query_bytes, partner_bytes, ObjectMatchOptions{});
  if (matches.size() < 8) return;
  std::vector<cv::Point2f> from, to;
  for (const cv::DMatch& m : matches) {
    from.push_back(query.keypoints[static_cast<std::size_t>(m.queryIdx)].pt);
    to.push_back(partner.keypoints[static_cast<std::size_t>(m.trainIdx)].pt);
  }
  cv::Mat mask;
  try {
    if (cv::findHomography(from, to, cv::RANSAC, 3.0, mask).empty() || mask.empty()) return;
  } catch (const cv::Exception&) {
    return;  // degenerate: nothing verified
  }
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (mask.at<std::uint8_t>(static_cast<int>(i)) == 0) continue;
    const bool q_salient = query.object_of_keypoint[static_cast<std::size_t>(matches[i].queryIdx)] >= 0;
    const bool p_salient = partner.object_of_keypoint[static_cast<std::size_t>(matches[i].trainIdx)] >= 0;
    ++share.correspondences;
    share.both_salient += q_salient && p_salient;
    share.stored_salient += p_salient;
  }
}

void PrintLedger(const Ledger& ledger) {
  std::printf("\nrecall ledger (ours): where each loop frame's best true match was lost\n");
  for (const std::string& stage : StageOrder()) {
    std::string frames;
    for (const LedgerRow& row : ledger.rows) {
      if (row.stage != stage) continue;
      if (!frames.empty()) frames.push_back(' ');
      frames.append(std::to_string(row.query_index));
    }
    std::printf("  %-46s %4d  %s\n", stage.c_str(), ledger.counts.at(stage), frames.c_str());
  }
  std::printf("  %-46s %4zu\n", "loop frames", ledger.rows.size());
  const CorrespondenceShare& s = ledger.share;
  if (s.correspondences > 0) {
    std::printf("  verified correspondences of the %ld best true pairs: %ld; both ends salient %.1f%%, "
                "stored end salient %.1f%%\n",
                s.pairs, s.correspondences, 100.0 * s.both_salient / s.correspondences,
                100.0 * s.stored_salient / s.correspondences);
  }
}

void WriteLedgerJson(JsonWriter& json, const Ledger& ledger) {
  json.BeginObject().Key("stages").BeginObject();
  for (const std::string& stage : StageOrder()) json.Key(stage).Integer(ledger.counts.at(stage));
  json.EndObject().Key("frames").BeginArray();
  for (const LedgerRow& row : ledger.rows) {
    json.BeginObject().Key("query").Integer(row.query_index).Key("partner").Integer(row.partner_index);
    json.Key("stage").String(row.stage).EndObject();
  }
  json.EndArray();
  const CorrespondenceShare& s = ledger.share;
  json.Key("correspondences").Integer(s.correspondences);
  json.Key("both_ends_salient").Integer(s.both_salient).Key("stored_end_salient").Integer(s.stored_salient);
  json.EndObject();
}

}  // namespace placerec::cli
