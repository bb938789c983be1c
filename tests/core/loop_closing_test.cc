// Loop closing on the shared Strecha sequences, through the real pipeline
// and place database with their default options: castle-P30's loop is
// closed (the last frames back to the first ones) with no false loop and
// nearly every loop frame found, and fountain-P11 (one arc, no revisit) and
// tour (three sites in turn) report no false loop, also with every photo
// sent twice (rehearsal); and the bucket search inside the SIFT-count window
// finds the scan's loop frames on castle-P30 and tour; temporal support
// does not flow from one place to another, and scales a loop's own
// evidence instead of adding to it.
#include <cstdio>
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <string>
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
// at each place would send it (the copies are rehearsed: RehearsalOptions);
// the loops reported, named by frame index, and what the database holds.
void RunFrames(const std::vector<SequenceFrame>& frames, int copies, const PlaceDatabaseOptions& options,
               std::vector<Detection>& detections, PlaceDatabaseStats& stats) {
  Pipeline pipeline(PipelineOptions{});
  PlaceDatabase db(options);
  std::map<std::int64_t, int> frame_of_scene;
  for (const SequenceFrame& frame : frames) {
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
        detections.push_back(Detection{frame.index, frame_of_scene.at(loop.scene.value), loop.score});
      }
    }
  }
  stats = db.stats();
}

// A shared sequence's frames and ground truth, not yet run; no frames when
// its files cannot be read.
SequenceRun LoadSequence(const std::string& name) {
  SequenceRun run;
  const std::string dir = *testing::DataRoot() + "/strecha-768/" + name;
  Result<std::vector<SequenceFrame>> frames = ReadSequence(dir + "/sequence.txt");
  Result<PairSet> gt = ReadPairs(dir + "/gt_pairs.txt");
  Result<PairSet> ambiguous = ReadPairs(dir + "/ambiguous_pairs.txt");
  EXPECT_TRUE(frames.ok() && gt.ok() && ambiguous.ok());
  if (!frames.ok() || !gt.ok() || !ambiguous.ok()) return run;
  run.frames = *frames;
  run.truth = GroundTruth{*gt, *ambiguous};
  return run;
}

SequenceRun RunSequence(const std::string& name, int copies = 1,
                        const PlaceDatabaseOptions& options = PlaceDatabaseOptions{}) {
  SequenceRun run = LoadSequence(name);
  RunFrames(run.frames, copies, options, run.detections, run.stats);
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

// The default options but for the search inside the SIFT-count window.
PlaceDatabaseOptions WithSearch(SketchSearch search) {
  PlaceDatabaseOptions options;
  options.index.search = search;
  return options;
}

// The frames that got a true loop at the default threshold, and the loops
// counted true and false.
struct Found {
  std::set<int> loop_frames;
  int true_loops = 0;
  int false_loops = 0;
};

Found FoundBy(const SequenceRun& run) {
  Found found;
  for (const Detection& d : run.detections) {
    const DetectionOutcome outcome = Classify(d, run.truth);
    if (outcome == DetectionOutcome::kTrue) {
      found.loop_frames.insert(d.query_index);
      ++found.true_loops;
    }
    found.false_loops += outcome == DetectionOutcome::kFalse;
  }
  return found;
}

// The bucket search (LSH banding of the sketches, core/README.md "Query time
// at fleet scale") against the scan of every landmark in the window: the
// same loop frames found, at least as many true loops, no false one. (Which
// earlier scene a loop names may differ where a few landmarks of equal
// standing are shortlisted in another order: on tour 88 true loops by the
// scan and 90 by the buckets, not all onto the same scenes.)
void ExpectTheScansLoops(const std::string& name) {
  const SequenceRun scan = RunSequence(name, 1, WithSearch(SketchSearch::kScan));
  const SequenceRun buckets = RunSequence(name, 1, WithSearch(SketchSearch::kBuckets));
  const Found by_scan = FoundBy(scan);
  const Found by_buckets = FoundBy(buckets);
  ASSERT_FALSE(by_scan.loop_frames.empty()) << name << ": the scan should close loops";
  EXPECT_EQ(by_buckets.loop_frames, by_scan.loop_frames) << name;
  EXPECT_GE(by_buckets.true_loops, by_scan.true_loops) << name;
  EXPECT_EQ(by_buckets.false_loops, 0) << name;
  int same = 0;
  for (std::size_t k = 0; k < std::min(scan.detections.size(), buckets.detections.size()); ++k) {
    same += buckets.detections[k].query_index == scan.detections[k].query_index &&
            buckets.detections[k].matched_index == scan.detections[k].matched_index;
  }
  std::printf("%s: %zu loops by the scan, %zu by the buckets, %d the same in order; loop frames %zu\n", name.c_str(),
              scan.detections.size(), buckets.detections.size(), same, by_scan.loop_frames.size());
}

TEST(LoopClosing, BucketSearchFindsTheScansLoopsOnCastle) {
  PLACEREC_REQUIRE_DATA();
  ExpectTheScansLoops("castle-P30");
}

TEST(LoopClosing, BucketSearchFindsTheScansLoopsOnTour) {
  PLACEREC_REQUIRE_DATA();
  ExpectTheScansLoops("tour");
}

// Temporal support (TemporalOptions) flows only along one place. Robot a
// walks Herz-Jesu 2-3 and then castle 11-12; robot b then sees Herz-Jesu 4,
// which closes on a's Herz-Jesu 3, and next castle 21, a view of another
// wall that RANSAC ties to castle 11 by a repeated detail (25 inliers, a
// score of 0.04 on its own). Castle 11 lies within the window of a's
// Herz-Jesu 3 in capture order, so without the continuity rule the
// Herz-Jesu loop's support lifts that false loop past the threshold and it
// is reported; with it, castle 21's own comparison with Herz-Jesu 3 fails, so
// no support flows from that loop.
bool Reported(const std::vector<Detection>& detections, int query, int matched) {
  return std::any_of(detections.begin(), detections.end(),
                     [&](const Detection& d) { return d.query_index == query && d.matched_index == matched; });
}

TEST(LoopClosing, TemporalSupportDoesNotFlowToAnotherPlace) {
  PLACEREC_REQUIRE_DATA();
  const std::string strecha = *testing::DataRoot() + "/strecha-768/";
  const auto photo = [&](const std::string& set, const std::string& name) {
    return strecha + set + "/images/" + name + ".jpg";
  };
  const std::vector<SequenceFrame> frames = {
      {0, photo("Herz-Jesus-P25", "0002"), RobotId{"a"}, 0.0},
      {1, photo("Herz-Jesus-P25", "0003"), RobotId{"a"}, 10.0},
      {2, photo("castle-P30", "0011"), RobotId{"a"}, 20.0},
      {3, photo("castle-P30", "0012"), RobotId{"a"}, 30.0},
      {4, photo("Herz-Jesus-P25", "0004"), RobotId{"b"}, 100.0},
      {5, photo("castle-P30", "0021"), RobotId{"b"}, 110.0},
  };
  PlaceDatabaseOptions without;
  without.temporal.require_continuity = false;
  std::vector<Detection> with_rule;
  std::vector<Detection> without_rule;
  PlaceDatabaseStats stats;
  RunFrames(frames, 1, PlaceDatabaseOptions{}, with_rule, stats);
  RunFrames(frames, 1, without, without_rule, stats);
  EXPECT_TRUE(Reported(with_rule, 4, 1)) << "Herz-Jesu 4 should close on Herz-Jesu 3";
  EXPECT_FALSE(Reported(with_rule, 5, 2)) << "castle 21 -> castle 11 is no loop";
  EXPECT_TRUE(Reported(without_rule, 5, 2)) << "the case this test stands for has gone: pick another";
}

// Temporal support scales a loop's own score (TemporalOptions::kScaled)
// instead of adding to it. Tour in the order drawn from seed 11 (photos of
// the three sites mixed, as `placerec eval --shuffle 11` decides them): a
// previous frame confirms m' and a chance neighbour of m' in capture order
// passes its own check with a dozen inliers; added support lifted that
// loop past the threshold, a false loop that left recall at 100% precision
// at 0.59 (2026-12-25). Scaled, it stays below: no false loop, and 0.91.
TEST(LoopClosing, ScaledSupportLiftsNoChanceLoopInAnotherOrder) {
  PLACEREC_REQUIRE_DATA();
  SequenceRun tour = LoadSequence("tour");
  ASSERT_FALSE(tour.frames.empty());
  const std::optional<GroundTruth> truth = ShuffleFrames(tour.frames, tour.truth, 11);
  ASSERT_TRUE(truth.has_value());
  const std::vector<SequenceFrame>& frames = tour.frames;
  PlaceDatabaseOptions added;
  added.temporal.combination = TemporalOptions::Combination::kAdded;
  added.geometry.min_score = 0.075;  // the threshold chosen with added support
  std::vector<Detection> scaled_loops;
  std::vector<Detection> added_loops;
  PlaceDatabaseStats stats;
  RunFrames(frames, 1, PlaceDatabaseOptions{}, scaled_loops, stats);
  RunFrames(frames, 1, added, added_loops, stats);
  const LoopEvaluator evaluator(frames, *truth, PlaceDatabaseOptions{}.min_time_gap_s);
  const LoopMetrics scaled = evaluator.Evaluate(scaled_loops);
  EXPECT_EQ(scaled.false_detections, 0);
  EXPECT_GE(evaluator.RecallAtFullPrecision(scaled_loops).recall, 0.85);
  EXPECT_GT(evaluator.Evaluate(added_loops).false_detections, 0)
      << "the case this test stands for has gone: pick another order";
}

}  // namespace
}  // namespace placerec
