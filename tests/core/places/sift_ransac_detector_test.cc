// The sift-ransac peer (core/sift_ransac_detector.h) on castle-P30: the
// detector placerec is measured against must itself find the loops, or the
// comparison means nothing.
#include <map>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "core/evaluation.h"
#include "core/image_decode.h"
#include "core/sequence.h"
#include "core/sift.h"
#include "core/places/sift_ransac_detector.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

TEST(SiftRansacDetector, FindsCastleLoops) {
  PLACEREC_REQUIRE_DATA();
  const std::string dir = *testing::DataRoot() + "/strecha-768/castle-P30";
  Result<std::vector<SequenceFrame>> frames = ReadSequence(dir + "/sequence.txt");
  Result<PairSet> gt = ReadPairs(dir + "/gt_pairs.txt");
  Result<PairSet> ambiguous = ReadPairs(dir + "/ambiguous_pairs.txt");
  ASSERT_TRUE(frames.ok() && gt.ok() && ambiguous.ok());
  SiftExtractor sift(SiftOptions{});
  SiftRansacDetector peer(SiftRansacOptions{});
  std::vector<Detection> detections;
  std::map<std::int64_t, int> index_of;
  for (const SequenceFrame& frame : *frames) {
    Result<cv::Mat> image = DecodeImage(testing::ReadFileBytes(frame.path), ImageLimits{});
    ASSERT_TRUE(image.ok()) << frame.path;
    Result<SiftFeatures> features = sift.Extract(*image);
    ASSERT_TRUE(features.ok());
    Result<std::optional<Loop>> loop = peer.Decide(*features, frame.robot, frame.time);
    ASSERT_TRUE(loop.ok()) << loop.status().ToString();
    if (*loop) {
      EXPECT_GE((*loop)->inliers, SiftRansacOptions{}.min_inliers);
      EXPECT_EQ((*loop)->score, (*loop)->inliers);
      detections.push_back({frame.index, index_of.at((*loop)->scene.value), (*loop)->score});
    }
    const SceneId id{static_cast<std::int64_t>(index_of.size()) + 1};
    ASSERT_TRUE(peer.Add(id, frame.robot, frame.time, *features).ok());
    index_of[id.value] = frame.index;
  }
  EXPECT_GT(peer.descriptors(), 0u);
  const LoopEvaluator evaluator(*frames, GroundTruth{*gt, *ambiguous}, SiftRansacOptions{}.min_time_gap_s);
  const FullPrecisionPoint best = evaluator.RecallAtFullPrecision(detections);
  // 0.93 (13 of 14) measured on 2026-12-17, as the issue reports for this detector.
  EXPECT_GE(best.recall, 0.85);
  bool closed = false;
  for (const Detection& d : detections) {
    closed |= d.query_index >= 25 && d.matched_index <= 9 && d.score >= best.threshold &&
              Classify(d, evaluator.truth()) == DetectionOutcome::kTrue;
  }
  EXPECT_TRUE(closed) << "no loop from frames 25-29 back to frames 0-9 at 100% precision";
}

TEST(SiftRansacDetector, NothingEligibleReportsNothing) {
  SiftRansacDetector peer(SiftRansacOptions{});
  SiftFeatures none;
  none.descriptors.create(0, 128, CV_32F);
  Result<std::optional<Loop>> loop = peer.Decide(none, RobotId{"r1"}, 0.0);
  ASSERT_TRUE(loop.ok());
  EXPECT_FALSE(loop->has_value());
}

TEST(SiftRansacDetector, OptionsAreValidated) {
  SiftRansacOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.min_inliers = 3;
  EXPECT_FALSE(options.Validate().ok());
  options = SiftRansacOptions{};
  options.ratio = 1.5;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace placerec
