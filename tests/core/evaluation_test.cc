// Loop-detection accuracy on hand-made detections whose figures are worked
// out in the comments, and on the real castle-P30 ground truth; a shuffled
// order of a sequence and its ground truth.
#include "core/evaluation.h"

#include <algorithm>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_data.h"

namespace placerec {
namespace {

using ::testing::HasSubstr;

SequenceFrame Frame(int index, const char* robot, double time) {
  return SequenceFrame{index, std::to_string(index) + ".jpg", RobotId{robot}, time};
}

// What a LoopMetrics counted, to compare whole.
std::tuple<int, int, int, int, int, int> Counts(const LoopMetrics& m) {
  return {m.detections, m.true_detections, m.false_detections, m.ignored_detections, m.loop_frames_detected,
          m.loop_pairs_detected};
}

// Six frames, min gap 60 s:
//   0 a t=0   1 a t=10   2 a t=100   3 b t=105   4 a t=200   5 a t=210
// GT pairs (0,1) (0,2) (2,3) (0,4) (1,4); ambiguous (3,5).
// Loop pairs: (0,2) 100 s, (2,3) other robot (5 s is enough), (0,4) 200 s,
// (1,4) 190 s; not (0,1): same robot 10 s apart. Loop frames: 2, 3, 4.
class EvaluationTest : public ::testing::Test {
 protected:
  std::vector<SequenceFrame> frames_ = {Frame(0, "a", 0),   Frame(1, "a", 10),  Frame(2, "a", 100),
                                        Frame(3, "b", 105), Frame(4, "a", 200), Frame(5, "a", 210)};
  GroundTruth truth_{PairSet{{0, 1}, {0, 2}, {2, 3}, {0, 4}, {1, 4}}, PairSet{{3, 5}}};
  LoopEvaluator eval_{frames_, truth_, 60.0};
  // Best score first:      true            true            ignored         false
  std::vector<Detection> detections_ = {{2, 0, 0.9}, {3, 2, 0.8}, {5, 3, 0.7}, {5, 1, 0.6},
                                        // true            true, but (0,1) is no loop
                                        {4, 1, 0.5}, {1, 0, 0.4}};
};

TEST_F(EvaluationTest, LoopPairsFollowTheDataReadme) {
  EXPECT_EQ(eval_.loop_pairs(), (PairSet{{0, 2}, {2, 3}, {0, 4}, {1, 4}}));
}

TEST_F(EvaluationTest, AllDetectionsCountedWhenNoThresholdIsGiven) {
  const LoopMetrics m = eval_.Evaluate(detections_);
  EXPECT_EQ(m.detections, 6);
  EXPECT_EQ(m.true_detections, 4);
  EXPECT_EQ(m.false_detections, 1);
  EXPECT_EQ(m.ignored_detections, 1);
  EXPECT_DOUBLE_EQ(m.precision, 4.0 / 5.0);  // the ignored one is in neither count
  EXPECT_EQ(m.loop_frames, 3);
  EXPECT_EQ(m.loop_frames_detected, 3);  // 2 by (2,0), 3 by (3,2), 4 by (4,1)
  EXPECT_DOUBLE_EQ(m.recall, 1.0);
  EXPECT_EQ(m.loop_pairs, 4);
  EXPECT_EQ(m.loop_pairs_detected, 3);  // (0,4) never reported
  EXPECT_DOUBLE_EQ(m.pair_recall, 0.75);
}

TEST_F(EvaluationTest, ThresholdKeepsScoresAtOrAboveIt) {
  const LoopMetrics m = eval_.Evaluate(detections_, 0.7);  // the first three
  EXPECT_EQ(m.detections, 3);
  EXPECT_EQ(m.true_detections, 2);
  EXPECT_EQ(m.false_detections, 0);
  EXPECT_EQ(m.ignored_detections, 1);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  EXPECT_DOUBLE_EQ(m.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.pair_recall, 2.0 / 4.0);
}

TEST_F(EvaluationTest, RecallAtFullPrecisionSweepsEveryScore) {
  // 0.9: recall 1/3; 0.8: 2/3; 0.7 adds an ignored one: still 2/3 at
  // precision 1 (the lower threshold is reported); 0.6 adds a false one, and
  // every lower threshold keeps it.
  const FullPrecisionPoint p = eval_.RecallAtFullPrecision(detections_);
  EXPECT_TRUE(p.reached);
  EXPECT_DOUBLE_EQ(p.threshold, 0.7);
  EXPECT_DOUBLE_EQ(p.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(p.pair_recall, 0.5);
}

TEST_F(EvaluationTest, RecallAtFullPrecisionDoesNotDependOnInputOrder) {
  std::vector<Detection> reversed(detections_.rbegin(), detections_.rend());
  const FullPrecisionPoint p = eval_.RecallAtFullPrecision(reversed);
  EXPECT_DOUBLE_EQ(p.threshold, 0.7);
  EXPECT_DOUBLE_EQ(p.recall, 2.0 / 3.0);
}

TEST_F(EvaluationTest, AFalseDetectionAtTheTopScoreLeavesNoFullPrecisionThreshold) {
  // (2,0) and the false (5,1) tie at the top: any threshold counts both.
  const std::vector<Detection> d = {{2, 0, 0.9}, {5, 1, 0.9}, {3, 2, 0.8}};
  const FullPrecisionPoint p = eval_.RecallAtFullPrecision(d);
  EXPECT_FALSE(p.reached);
  EXPECT_DOUBLE_EQ(p.recall, 0.0);
}

TEST_F(EvaluationTest, PrecisionRecallCurveHasAPointPerScoreHighestFirst) {
  //  score  counted so far                    precision  recall  pair recall
  //  0.9    true                              1          1/3     1/4
  //  0.8    true true                         1          2/3     2/4
  //  0.7    + ignored                         1          2/3     2/4
  //  0.6    + false                           2/3        2/3     2/4
  //  0.5    + true (frame 4)                  3/4        1       3/4
  //  0.4    + true, no loop (0,1)             4/5        1       3/4
  const std::vector<LoopMetrics> curve = eval_.PrecisionRecallCurve(detections_);
  ASSERT_EQ(curve.size(), 6u);
  const double threshold[] = {0.9, 0.8, 0.7, 0.6, 0.5, 0.4};
  const double precision[] = {1, 1, 1, 2.0 / 3, 3.0 / 4, 4.0 / 5};
  const double recall[] = {1.0 / 3, 2.0 / 3, 2.0 / 3, 2.0 / 3, 1, 1};
  const double pair_recall[] = {0.25, 0.5, 0.5, 0.5, 0.75, 0.75};
  for (std::size_t i = 0; i < curve.size(); ++i) {
    SCOPED_TRACE("point " + std::to_string(i));
    EXPECT_DOUBLE_EQ(curve[i].threshold, threshold[i]);
    EXPECT_EQ(curve[i].detections, static_cast<int>(i) + 1);
    EXPECT_DOUBLE_EQ(curve[i].precision, precision[i]);
    EXPECT_DOUBLE_EQ(curve[i].recall, recall[i]);
    EXPECT_DOUBLE_EQ(curve[i].pair_recall, pair_recall[i]);
    EXPECT_EQ(curve[i].loop_frames, 3);
    EXPECT_EQ(curve[i].loop_pairs, 4);
  }
  EXPECT_EQ(curve[2].ignored_detections, 1);
  EXPECT_EQ(curve[3].false_detections, 1);
}

TEST_F(EvaluationTest, EveryCurvePointIsEvaluateAtItsThreshold) {
  // Shuffled, with ties: (5,1) and (4,1) share 0.6, (1,0) and (3,2) 0.8.
  const std::vector<Detection> d = {{5, 1, 0.6}, {1, 0, 0.8}, {2, 0, 0.9}, {4, 1, 0.6}, {3, 2, 0.8}, {5, 3, 0.2}};
  const std::vector<LoopMetrics> curve = eval_.PrecisionRecallCurve(d);
  ASSERT_EQ(curve.size(), 4u);  // 0.9, 0.8, 0.6, 0.2
  for (const LoopMetrics& point : curve) {
    SCOPED_TRACE("threshold " + std::to_string(point.threshold));
    const LoopMetrics m = eval_.Evaluate(d, point.threshold);
    EXPECT_EQ(Counts(point), Counts(m));
    EXPECT_DOUBLE_EQ(point.precision, m.precision);
    EXPECT_DOUBLE_EQ(point.recall, m.recall);
    EXPECT_DOUBLE_EQ(point.pair_recall, m.pair_recall);
  }
  EXPECT_EQ(curve[1].detections, 3);  // both 0.8s join the 0.9 at once
}

TEST_F(EvaluationTest, FullPrecisionOnCurveIsTheLastPointWithoutAFalseDetection) {
  const std::vector<LoopMetrics> curve = eval_.PrecisionRecallCurve(detections_);
  const FullPrecisionPoint p = FullPrecisionOnCurve(curve);
  EXPECT_TRUE(p.reached);
  EXPECT_DOUBLE_EQ(p.threshold, curve[2].threshold);
  EXPECT_DOUBLE_EQ(p.recall, curve[2].recall);
  // Without its first three points every point counts the false detection.
  EXPECT_FALSE(FullPrecisionOnCurve(std::span(curve).subspan(3)).reached);
  EXPECT_FALSE(FullPrecisionOnCurve({}).reached);
}

TEST_F(EvaluationTest, NoDetectionsMeansPrecisionOneAndRecallZero) {
  const LoopMetrics m = eval_.Evaluate({});
  EXPECT_EQ(m.detections, 0);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  EXPECT_DOUBLE_EQ(m.recall, 0.0);
  EXPECT_DOUBLE_EQ(m.pair_recall, 0.0);
  EXPECT_FALSE(eval_.RecallAtFullPrecision({}).reached);
  EXPECT_TRUE(eval_.PrecisionRecallCurve({}).empty());
}

TEST_F(EvaluationTest, IgnoredDetectionsAloneKeepPrecisionOne) {
  const std::vector<Detection> d = {{5, 3, 0.5}};
  const LoopMetrics m = eval_.Evaluate(d);
  EXPECT_EQ(m.ignored_detections, 1);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  const FullPrecisionPoint p = eval_.RecallAtFullPrecision(d);
  EXPECT_TRUE(p.reached);
  EXPECT_DOUBLE_EQ(p.recall, 0.0);
}

TEST_F(EvaluationTest, RepeatedDetectionsOfOneFrameCountOnceForRecall) {
  // Frame 4 matches both 0 and 1: two true detections, one loop frame.
  const std::vector<Detection> d = {{4, 0, 0.6}, {4, 1, 0.5}};
  const LoopMetrics m = eval_.Evaluate(d);
  EXPECT_EQ(m.true_detections, 2);
  EXPECT_EQ(m.loop_frames_detected, 1);
  EXPECT_DOUBLE_EQ(m.recall, 1.0 / 3.0);
  EXPECT_EQ(m.loop_pairs_detected, 2);
}

TEST(Classify, UsesEitherOrderAndGtWinsOverAmbiguous) {
  const GroundTruth truth{PairSet{{1, 4}, {2, 3}}, PairSet{{2, 3}, {0, 5}}};
  EXPECT_EQ(Classify({4, 1, 0.5}, truth), DetectionOutcome::kTrue);
  EXPECT_EQ(Classify({1, 4, 0.5}, truth), DetectionOutcome::kTrue);
  EXPECT_EQ(Classify({3, 2, 0.5}, truth), DetectionOutcome::kTrue);  // in both files
  EXPECT_EQ(Classify({5, 0, 0.5}, truth), DetectionOutcome::kIgnored);
  EXPECT_EQ(Classify({5, 1, 0.5}, truth), DetectionOutcome::kFalse);
}

TEST(IsLoopPair, AnotherRobotNeedsNoGapTheSameRobotDoes) {
  const SequenceFrame m = Frame(0, "alpha", 100);
  EXPECT_TRUE(IsLoopPair(m, Frame(1, "bravo", 100), 60));   // simultaneous, other robot
  EXPECT_TRUE(IsLoopPair(m, Frame(1, "bravo", 50), 60));    // even earlier in time
  EXPECT_FALSE(IsLoopPair(m, Frame(1, "alpha", 159), 60));
  EXPECT_TRUE(IsLoopPair(m, Frame(1, "alpha", 160), 60));   // the gap is inclusive
  EXPECT_TRUE(IsLoopPair(m, Frame(1, "alpha", 40), 60));    // |t_q - t_m|
  EXPECT_FALSE(IsLoopPair(Frame(1, "alpha", 0), Frame(1, "bravo", 0), 60));  // m must be earlier
  EXPECT_FALSE(IsLoopPair(Frame(2, "alpha", 0), Frame(1, "bravo", 0), 60));
}

TEST(LoopEvaluator, CrossRobotGtPairsAreLoopsAtAnyTimeGap) {
  // Two robots at the same spot 5 s apart, and robot a's own revisit 30 s on.
  const std::vector<SequenceFrame> frames = {Frame(0, "a", 0), Frame(1, "b", 5), Frame(2, "a", 30)};
  const GroundTruth truth{PairSet{{0, 1}, {0, 2}, {1, 2}}, {}};
  LoopEvaluator eval(frames, truth, 60.0);
  EXPECT_EQ(eval.loop_pairs(), (PairSet{{0, 1}, {1, 2}}));  // not (0,2): a, 30 s
  const std::vector<Detection> d = {{1, 0, 0.5}, {2, 0, 0.4}};
  const LoopMetrics m = eval.Evaluate(d);
  EXPECT_EQ(m.true_detections, 2);
  EXPECT_EQ(m.loop_frames, 2);           // frames 1 and 2
  EXPECT_EQ(m.loop_frames_detected, 2);  // frame 2's true (0,2) counts: a true detection
  EXPECT_EQ(m.loop_pairs_detected, 1);   // but (0,2) is no loop pair
}

TEST(LoopEvaluator, PairsOfUnknownFramesAreNoLoopsAndAreReported) {
  const std::vector<SequenceFrame> frames = {Frame(0, "a", 0), Frame(1, "a", 100)};
  LoopEvaluator eval(frames, GroundTruth{PairSet{{0, 1}, {1, 7}}, {}}, 60.0);
  EXPECT_EQ(eval.loop_pairs(), (PairSet{{0, 1}}));
  EXPECT_TRUE(CheckPairsInSequence(PairSet{{0, 1}}, frames).ok());
  const Status s = CheckPairsInSequence(PairSet{{0, 1}, {1, 7}}, frames);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("frame 7 is not in the sequence"));
}

// A shuffled order keeps every frame once, renumbered 0..n-1 in its new
// order with the sorted capture times, and names the same photos in every
// ground-truth pair; one seed gives one order, another seed another.
TEST_F(EvaluationTest, ShuffledFramesKeepTheirPhotosAndGroundTruth) {
  std::vector<SequenceFrame> shuffled = frames_;
  const std::optional<GroundTruth> truth = ShuffleFrames(shuffled, truth_, 7);
  ASSERT_TRUE(truth.has_value());
  ASSERT_EQ(shuffled.size(), frames_.size());
  std::map<std::string, int> new_index;
  for (std::size_t i = 0; i < shuffled.size(); ++i) {
    EXPECT_EQ(shuffled[i].index, static_cast<int>(i));
    if (i > 0) {
      EXPECT_GE(shuffled[i].time, shuffled[i - 1].time);
    }
    new_index[shuffled[i].path] = shuffled[i].index;
  }
  ASSERT_EQ(new_index.size(), frames_.size());  // every photo once
  const auto renumbered = [&](const PairSet& pairs) {
    PairSet out;
    for (const auto& [a, b] : pairs) {
      out.insert(std::minmax(new_index.at(frames_[a].path), new_index.at(frames_[b].path)));
    }
    return out;
  };
  EXPECT_EQ(truth->loops, renumbered(truth_.loops));
  EXPECT_EQ(truth->ignored, renumbered(truth_.ignored));

  std::vector<SequenceFrame> again = frames_;
  ShuffleFrames(again, truth_, 7);
  std::vector<SequenceFrame> other = frames_;
  ShuffleFrames(other, truth_, 8);
  const auto paths = [](const std::vector<SequenceFrame>& frames) {
    std::vector<std::string> out;
    for (const SequenceFrame& f : frames) out.push_back(f.path);
    return out;
  };
  EXPECT_EQ(paths(again), paths(shuffled));
  EXPECT_NE(paths(other), paths(shuffled));
  EXPECT_NE(paths(shuffled), paths(frames_));
  EXPECT_FALSE(ShuffleFrames(again, std::nullopt, 7).has_value());
}

TEST(LoopEvaluatorOnData, CastleGroundTruthHasLoopsAfterTheMinuteGap) {
  PLACEREC_REQUIRE_DATA();
  const std::string dir = *testing::DataRoot() + "/strecha-768/castle-P30";
  Result<std::vector<SequenceFrame>> frames = ReadSequence(dir + "/sequence.txt");
  Result<PairSet> gt = ReadPairs(dir + "/gt_pairs.txt");
  Result<PairSet> ambiguous = ReadPairs(dir + "/ambiguous_pairs.txt");
  ASSERT_TRUE(frames.ok() && gt.ok() && ambiguous.ok());
  EXPECT_TRUE(CheckPairsInSequence(*gt, *frames).ok());
  EXPECT_TRUE(CheckPairsInSequence(*ambiguous, *frames).ok());
  LoopEvaluator eval(*frames, GroundTruth{*gt, *ambiguous}, 60.0);
  // 10 s between photos: a loop pair is at least 6 frames apart.
  ASSERT_FALSE(eval.loop_pairs().empty());
  for (const auto& [m, q] : eval.loop_pairs()) EXPECT_GE(q - m, 6);
  // Detecting exactly the loop pairs is perfect.
  std::vector<Detection> perfect;
  for (const auto& [m, q] : eval.loop_pairs()) perfect.push_back({q, m, 1.0});
  const LoopMetrics metrics = eval.Evaluate(perfect);
  EXPECT_DOUBLE_EQ(metrics.precision, 1.0);
  EXPECT_DOUBLE_EQ(metrics.recall, 1.0);
  EXPECT_DOUBLE_EQ(metrics.pair_recall, 1.0);
}

}  // namespace
}  // namespace placerec
