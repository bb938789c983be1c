// Loop closing on the shared Strecha sequences, through the real pipeline
// and place database with their default options: castle-P30's loop is
// closed (the last frames back to the first ones) with no false loop and
// nearly every loop frame found, and fountain-P11 (one arc, no revisit) and
// tour (three sites in turn) report no false loop, also with every photo
// sent twice (rehearsal).
#include <cstdio>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "core/evaluation.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "core/sequence.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

struct SequenceRun {
  std::vector<SequenceFrame> frames;
  GroundTruth truth;
  std::vector<Detection> detections;  // a copy's loops count as its frame's
  PlaceDatabaseStats stats;
};

// Each frame decided `copies` times, 1 s apart, as a robot standing still
// at each place would send it (the copies are rehearsed: RehearsalOptions).
SequenceRun RunSequence(const std::string& name, int copies = 1,
                        const PlaceDatabaseOptions& options = PlaceDatabaseOptions{}) {
  SequenceRun run;
  const std::string dir = *testing::DataRoot() + "/strecha-768/" + name;
  Result<std::vector<SequenceFrame>> frames = ReadSequence(dir + "/sequence.txt");
  Result<PairSet> gt = ReadPairs(dir + "/gt_pairs.txt");
  Result<PairSet> ambiguous = ReadPairs(dir + "/ambiguous_pairs.txt");
  EXPECT_TRUE(frames.ok() && gt.ok() && ambiguous.ok());
  if (!frames.ok() || !gt.ok() || !ambiguous.ok()) return run;
  run.frames = *frames;
  run.truth = GroundTruth{*gt, *ambiguous};
  Pipeline pipeline(PipelineOptions{});
  PlaceDatabase db(options);
  std::map<std::int64_t, int> frame_of_scene;
  for (const SequenceFrame& frame : run.frames) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(frame.path));
    EXPECT_TRUE(scene.ok()) << frame.path;
    if (!scene.ok()) continue;
    for (int copy = 0; copy < copies; ++copy) {
      Result<Decision> decision = db.Decide(*scene, frame.robot, frame.time + copy);
      EXPECT_TRUE(decision.ok());
      if (!decision.ok()) continue;
      db.Apply(*decision);
      if (!decision->rehearsal) frame_of_scene[decision->scene.id.value] = frame.index;
      for (const Loop& loop : decision->loops) {
        run.detections.push_back(Detection{frame.index, frame_of_scene.at(loop.scene.value), loop.score});
      }
    }
  }
  run.stats = db.stats();
  return run;
}

void ExpectNoFalseLoop(const SequenceRun& run) {
  for (const Detection& d : run.detections) {
    EXPECT_NE(Classify(d, run.truth), DetectionOutcome::kFalse)
        << "false loop " << d.query_index << " -> " << d.matched_index << " (score " << d.score << ")";
  }
}

TEST(LoopClosing, CastleLoopIsClosedWithNoFalseLoop) {
  PLACEREC_REQUIRE_DATA();
  const SequenceRun run = RunSequence("castle-P30");
  ExpectNoFalseLoop(run);
  bool closed = false;
  for (const Detection& d : run.detections) {
    closed |= d.query_index >= 25 && d.matched_index <= 9 &&
              Classify(d, run.truth) == DetectionOutcome::kTrue;
  }
  EXPECT_TRUE(closed) << "no loop from frames 25-29 back to frames 0-9";
}

TEST(LoopClosing, CastleFindsNearlyEveryLoopFrame) {
  PLACEREC_REQUIRE_DATA();
  const SequenceRun run = RunSequence("castle-P30");
  const LoopEvaluator evaluator(run.frames, run.truth, PlaceDatabaseOptions{}.min_time_gap_s);
  const LoopMetrics metrics = evaluator.Evaluate(run.detections);
  EXPECT_EQ(metrics.false_detections, 0);
  // 13 of 14 measured on 2026-12-17 (core/README.md); the sift-ransac peer finds 13 too.
  EXPECT_GE(metrics.recall, 0.85) << metrics.loop_frames_detected << " of " << metrics.loop_frames;
}

TEST(LoopClosing, FountainHasNoFalseLoop) {
  PLACEREC_REQUIRE_DATA();
  ExpectNoFalseLoop(RunSequence("fountain-P11"));
}

TEST(LoopClosing, TourHasNoFalseLoop) {
  PLACEREC_REQUIRE_DATA();
  ExpectNoFalseLoop(RunSequence("tour"));
}

// Rehearsal on a real revisit: tour with every photo sent twice (a robot
// standing still at each place) stores each place once, and its loops are
// still reported, with no false one.
TEST(LoopClosing, TourStandingStillStoresEachPlaceOnceAndStillReportsItsLoops) {
  PLACEREC_REQUIRE_DATA();
  const SequenceRun run = RunSequence("tour", 2);
  EXPECT_EQ(run.stats.scenes, run.frames.size());
  EXPECT_EQ(run.stats.rehearsals, run.frames.size());
  ExpectNoFalseLoop(run);
  const LoopEvaluator evaluator(run.frames, run.truth, PlaceDatabaseOptions{}.min_time_gap_s);
  const LoopMetrics metrics = evaluator.Evaluate(run.detections);
  std::printf("tour standing still: %d of %d loop frames found\n", metrics.loop_frames_detected, metrics.loop_frames);
  EXPECT_GE(metrics.recall, 0.8) << metrics.loop_frames_detected << " of " << metrics.loop_frames;
}

// The search inside the SIFT-count window with `search` and `band_rows`.
PlaceDatabaseOptions WithSearch(SketchSearch search, int band_rows) {
  PlaceDatabaseOptions options;
  options.index.search = search;
  options.index.band_rows = band_rows;
  return options;
}

// The bucket search (LSH banding of the sketches, core/README.md "Query time
// at fleet scale") against the scan of every landmark in the window: the
// same loops, frame for frame, with the same scores.
void ExpectSameDetectionsAsTheScan(const std::string& name, int band_rows) {
  const SequenceRun scan = RunSequence(name, 1, WithSearch(SketchSearch::kScan, 1));
  const SequenceRun buckets = RunSequence(name, 1, WithSearch(SketchSearch::kBuckets, band_rows));
  ASSERT_FALSE(scan.detections.empty()) << name << ": the scan should close loops";
  ASSERT_EQ(buckets.detections.size(), scan.detections.size()) << name << ", " << band_rows << " rows a band";
  for (std::size_t k = 0; k < scan.detections.size(); ++k) {
    EXPECT_EQ(buckets.detections[k].query_index, scan.detections[k].query_index) << name << " detection " << k;
    EXPECT_EQ(buckets.detections[k].matched_index, scan.detections[k].matched_index) << name << " detection " << k;
    EXPECT_DOUBLE_EQ(buckets.detections[k].score, scan.detections[k].score) << name << " detection " << k;
  }
}

TEST(LoopClosing, BucketSearchFindsTheScansLoopsOnCastle) {
  PLACEREC_REQUIRE_DATA();
  ExpectSameDetectionsAsTheScan("castle-P30", LandmarkIndexOptions{}.band_rows);
}

TEST(LoopClosing, BucketSearchFindsTheScansLoopsOnTour) {
  PLACEREC_REQUIRE_DATA();
  ExpectSameDetectionsAsTheScan("tour", LandmarkIndexOptions{}.band_rows);
}

}  // namespace
}  // namespace placerec
