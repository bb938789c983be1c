// The place database's logic on scenes built from objects with known
// descriptors: index objects (re-observation), landmarks (found or joined),
// step 5 (object counts, matched fraction, time gap, other robots), the
// read-only query and the rebuild from stored decisions.
#include <algorithm>
#include <atomic>
#include <limits>
#include <optional>
#include <string>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "tests/core/places/synthetic_scenes.h"

namespace placerec {
namespace {

class PlaceDatabaseTest : public ::testing::Test {
 protected:
  PlaceDatabaseTest() : rng_(42) {
    for (int i = 0; i < 12; ++i) place_a_.push_back(RandomObject(rng_, 30 + i));
    for (int i = 0; i < 12; ++i) place_b_.push_back(RandomObject(rng_, 30 + i));
  }

  // A view of a place: the objects [first, first + count) re-observed.
  SceneDescription View(const std::vector<SalientObject>& place, int first, int count) {
    return ViewOf(place, first, count, rng_);
  }

  Decision Submit(PlaceDatabase& db, const SceneDescription& scene, const std::string& robot, double t) {
    return DecideAndApply(db, scene, robot, t);
  }

  std::mt19937 rng_;
  std::vector<SalientObject> place_a_;
  std::vector<SalientObject> place_b_;
};

TEST_F(PlaceDatabaseTest, FirstFrameHasNoIndexObjectsAndIsANewPlace) {
  PlaceDatabase db(PlaceDatabaseOptions{});
  const Decision d = Submit(db, View(place_a_, 0, 8), "r1", 0.0);
  EXPECT_TRUE(d.new_place());
  EXPECT_EQ(d.stats.index_objects, 0);
  EXPECT_EQ(d.scene.id.value, 1);
  EXPECT_EQ(db.stats().scenes, 1u);
  EXPECT_EQ(db.stats().landmarks, 0u);
}

TEST_F(PlaceDatabaseTest, ReobservedObjectsBecomeIndexObjectsOnBothFrames) {
  PlaceDatabase db(StoringEveryFrame());
  Submit(db, View(place_a_, 0, 8), "r1", 0.0);
  // Objects 4..7 are seen again, 8..11 are new.
  const Decision d = Submit(db, View(place_a_, 4, 8), "r1", 10.0);
  int index = 0;
  for (bool b : d.index_object) index += b;
  EXPECT_EQ(index, 4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(d.index_object[static_cast<std::size_t>(i)]) << i;
  EXPECT_EQ(d.promoted.size(), 4u);  // the first frame's 4..7
  // The promoted earlier objects found landmarks; the re-observations joined them.
  EXPECT_EQ(db.stats().landmarks, 4u);
  EXPECT_EQ(d.stats.landmark_matches, 4);
  EXPECT_TRUE(d.new_place());  // only 10 s apart: no loop with the frame before
}

TEST_F(PlaceDatabaseTest, RevisitAfterTheTimeGapIsALoop) {
  PlaceDatabase db(StoringEveryFrame());
  Submit(db, View(place_a_, 0, 8), "r1", 0.0);
  Submit(db, View(place_a_, 1, 8), "r1", 10.0);
  Submit(db, View(place_b_, 0, 8), "r1", 100.0);
  Submit(db, View(place_b_, 1, 8), "r1", 110.0);
  const Decision back = Submit(db, View(place_a_, 1, 8), "r1", 200.0);
  ASSERT_FALSE(back.new_place());
  const Loop& best = back.loops.front();
  EXPECT_TRUE(best.scene.value == 1 || best.scene.value == 2) << best.scene.value;
  EXPECT_GE(best.score, 0.5);
  EXPECT_EQ(best.robot.value, "r1");
  EXPECT_FALSE(best.pairs.empty());
  for (const Loop& loop : back.loops) EXPECT_LE(loop.scene.value, 2) << "matched the other place";
}

TEST_F(PlaceDatabaseTest, SameRobotWithinTheGapIsNoLoopButAnotherRobotIs) {
  PlaceDatabaseOptions options = StoringEveryFrame();
  options.min_time_gap_s = 60.0;
  PlaceDatabase db(options);
  Submit(db, View(place_a_, 0, 8), "r1", 0.0);
  Submit(db, View(place_a_, 1, 8), "r1", 10.0);
  // 30 s later the same robot at the same place: too soon for a loop.
  EXPECT_TRUE(Submit(db, View(place_a_, 1, 8), "r1", 30.0).new_place());
  // Another robot there at once: a loop, no gap needed.
  Submit(db, View(place_a_, 2, 8), "r2", 31.0);
  const Decision d = Submit(db, View(place_a_, 1, 8), "r2", 41.0);
  ASSERT_FALSE(d.new_place());
  bool other_robot = false;
  for (const Loop& loop : d.loops) other_robot |= loop.robot.value == "r1";
  EXPECT_TRUE(other_robot);
}

TEST_F(PlaceDatabaseTest, ObjectCountsMustBeClose) {
  PlaceDatabaseOptions options;
  options.min_object_count_ratio = 0.5;
  PlaceDatabase db(options);
  Submit(db, View(place_a_, 0, 12), "r1", 0.0);
  Submit(db, View(place_a_, 0, 12), "r1", 10.0);
  // 3 objects against 12: |O_c| is not close to |O_m|.
  const Decision d = Submit(db, View(place_a_, 0, 3), "r1", 200.0);
  EXPECT_TRUE(d.new_place());
  EXPECT_GT(d.stats.compared, 0);
}

TEST_F(PlaceDatabaseTest, QueryRanksWithoutWriting) {
  PlaceDatabase db(StoringEveryFrame());
  Submit(db, View(place_a_, 0, 8), "r1", 0.0);
  Submit(db, View(place_a_, 1, 8), "r1", 10.0);
  Submit(db, View(place_b_, 0, 8), "r1", 100.0);
  Submit(db, View(place_b_, 1, 8), "r1", 110.0);
  const PlaceDatabaseStats before = db.stats();
  Result<std::vector<Loop>> ranked = db.Query(View(place_b_, 1, 8), 3);
  ASSERT_TRUE(ranked.ok());
  ASSERT_FALSE(ranked->empty());
  EXPECT_GE(ranked->front().scene.value, 3);  // place b's scenes are 3 and 4
  EXPECT_LE(ranked->size(), 3u);
  const PlaceDatabaseStats after = db.stats();
  EXPECT_EQ(after.scenes, before.scenes);
  EXPECT_EQ(after.landmarks, before.landmarks);
  EXPECT_EQ(db.Query(View(place_b_, 1, 8), 0).status().code(), StatusCode::kInvalidArgument);
}

// The reader-writer lock: three robots decide and apply their own frames
// on their own threads while another thread queries and reads the stats;
// every frame lands, in its robot's order, and queries never fail (TSan
// runs this: scripts/sanitize.sh thread).
RobotId NumberedRobot(int r) {
  std::string name("r");
  name += std::to_string(r);  // appended, not "r" + ...: GCC 12 warns (-Wrestrict) on that form
  return RobotId{name};
}

TEST_F(PlaceDatabaseTest, ThreeRobotsAndAReaderAtOnceLeaveOneConsistentIndex) {
  constexpr int kRobots = 3;
  constexpr int kFrames = 6;
  std::vector<std::vector<SceneDescription>> views(kRobots);
  for (int r = 0; r < kRobots; ++r) {
    for (int f = 0; f < kFrames; ++f) views[r].push_back(View(f % 2 == 0 ? place_a_ : place_b_, f % 3, 8));
  }
  const SceneDescription probe = View(place_a_, 1, 8);
  PlaceDatabase db(StoringEveryFrame());
  std::atomic<int> robots_done{0};
  std::vector<std::vector<SceneId>> scenes(kRobots);
  std::vector<std::thread> robots;
  for (int r = 0; r < kRobots; ++r) {
    robots.emplace_back([&, r] {
      for (int f = 0; f < kFrames; ++f) {
        Result<Decision> d = db.Decide(views[r][f], NumberedRobot(r), 100.0 * f);
        if (!d.ok()) break;
        db.Apply(*d);
        scenes[r].push_back(d->scene.id);
      }
      ++robots_done;
    });
  }
  int queries = 0;
  int failed_queries = 0;
  while (robots_done.load() < kRobots) {
    failed_queries += db.Query(probe, 3).ok() ? 0 : 1;
    ++queries;
    db.stats();
  }
  for (std::thread& t : robots) t.join();
  EXPECT_GT(queries, 0);
  EXPECT_EQ(failed_queries, 0);
  EXPECT_EQ(db.stats().scenes, static_cast<std::size_t>(kRobots * kFrames));
  for (int r = 0; r < kRobots; ++r) {
    const RobotId robot = NumberedRobot(r);
    ASSERT_EQ(scenes[r].size(), static_cast<std::size_t>(kFrames));
    EXPECT_TRUE(std::is_sorted(scenes[r].begin(), scenes[r].end()));
    EXPECT_EQ(db.LastCaptureTime(robot), 100.0 * (kFrames - 1));
    for (int f = 0; f < kFrames; ++f) EXPECT_EQ(db.FindScene(robot, 100.0 * f), scenes[r][f]);
  }
  Result<std::vector<Loop>> ranked = db.Query(probe, 3);
  ASSERT_TRUE(ranked.ok());
  EXPECT_FALSE(ranked->empty());
}

// The same scenes, landmarks, descriptors and query answers in both.
void ExpectSameAnswers(const PlaceDatabase& original, const PlaceDatabase& rebuilt, const SceneDescription& probe) {
  EXPECT_EQ(rebuilt.stats().scenes, original.stats().scenes);
  EXPECT_EQ(rebuilt.stats().landmarks, original.stats().landmarks);
  EXPECT_EQ(rebuilt.stats().descriptors, original.stats().descriptors);
  Result<std::vector<Loop>> a = original.Query(probe, 5);
  Result<std::vector<Loop>> b = rebuilt.Query(probe, 5);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_FALSE(a->empty());
  ASSERT_EQ(a->size(), b->size());
  for (std::size_t i = 0; i < a->size(); ++i) {
    EXPECT_EQ((*a)[i].scene, (*b)[i].scene);
    EXPECT_DOUBLE_EQ((*a)[i].score, (*b)[i].score);
  }
}

TEST_F(PlaceDatabaseTest, RestoringTheStoredDecisionsGivesTheSameAnswers) {
  PlaceDatabase original(StoringEveryFrame());
  std::vector<Decision> stored;
  stored.push_back(Submit(original, View(place_a_, 0, 8), "r1", 0.0));
  stored.push_back(Submit(original, View(place_a_, 1, 8), "r1", 10.0));
  stored.push_back(Submit(original, View(place_b_, 0, 8), "r2", 20.0));
  stored.push_back(Submit(original, View(place_b_, 1, 8), "r2", 30.0));
  const SceneDescription probe = View(place_a_, 1, 8);

  PlaceDatabase rebuilt(StoringEveryFrame());
  for (const Decision& d : stored) rebuilt.Restore(d);
  ExpectSameAnswers(original, rebuilt, probe);

  // As RebuildIndex does it: descriptors moved in by another thread, then
  // each decision restored by move.
  PlaceDatabase moved(StoringEveryFrame());
  std::vector<Decision> copies = stored;
  std::thread reader([&] {
    for (Decision& d : copies) moved.PrepareRestore(d);
  });
  reader.join();
  for (Decision& d : copies) moved.Restore(std::move(d));
  ExpectSameAnswers(original, moved, probe);

  // New ids continue after the largest restored one.
  Result<Decision> next = rebuilt.Decide(probe, RobotId{"r1"}, 500.0);
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next->scene.id.value, 5);
}

TEST_F(PlaceDatabaseTest, BadInputIsRefusedAndChangesNothing) {
  PlaceDatabase db(PlaceDatabaseOptions{});
  EXPECT_EQ(db.Decide(View(place_a_, 0, 4), RobotId{""}, 0.0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(db.Decide(View(place_a_, 0, 4), RobotId{"r1"}, std::nan("")).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(db.stats().scenes, 0u);
  // A frame without salient objects is stored as a new place with nothing to index.
  const Decision empty = Submit(db, SceneOf({}), "r1", 0.0);
  EXPECT_TRUE(empty.new_place());
  EXPECT_TRUE(empty.scene.objects.empty());
}

TEST_F(PlaceDatabaseTest, AStoredSceneCopyOwnsItsDescriptorsAfterTheDatabaseIsGone) {
  std::optional<StoredScene> copy;
  Decision d;
  {
    PlaceDatabase db(PlaceDatabaseOptions{});
    d = Submit(db, View(place_a_, 0, 6), "r1", 0.0);
    copy = db.GetScene(d.scene.id);
    ASSERT_TRUE(copy.has_value());
    // The database keeps its own copy of the descriptors, not the decision's.
    const std::optional<StoredScene> again = db.GetScene(d.scene.id);
    EXPECT_NE(again->objects[0].descriptors.data, d.scene.objects[0].descriptors.data);
  }
  ASSERT_EQ(copy->objects.size(), d.scene.objects.size());
  for (std::size_t i = 0; i < copy->objects.size(); ++i) {
    EXPECT_EQ(cv::countNonZero(copy->objects[i].descriptors != d.scene.objects[i].descriptors), 0) << i;
  }
}

// Rehearsal: a robot standing still at one place for 100 s (a frame a
// second, past the 60 s gap) leaves one scene of weight 100; every frame is
// answered, none closes a loop onto the scene it stayed at, and each is
// found again by its capture time.
TEST_F(PlaceDatabaseTest, StandingStillLeavesOneSceneOfGrowingWeight) {
  PlaceDatabase db(PlaceDatabaseOptions{});
  const SceneId first = Submit(db, View(place_a_, 0, 8), "r1", 0.0).scene.id;
  for (int t = 1; t < 100; ++t) {
    const Decision d = Submit(db, View(place_a_, 0, 8), "r1", t);
    ASSERT_TRUE(d.rehearsal.has_value()) << "frame at " << t << " s stored";
    EXPECT_EQ(d.rehearsal->into, first);
    EXPECT_EQ(d.place(), first);
    EXPECT_GE(d.rehearsal->overlap, PlaceDatabaseOptions{}.rehearsal.min_overlap);
    EXPECT_TRUE(d.new_place()) << "a loop onto the scene the robot stayed at, at " << t << " s";
    EXPECT_TRUE(d.promoted.empty());
    EXPECT_TRUE(d.landmark_of.empty());
  }
  EXPECT_EQ(db.stats().scenes, 1u);
  EXPECT_EQ(db.stats().rehearsals, 99u);
  const std::optional<StoredScene> scene = db.GetScene(first);
  ASSERT_TRUE(scene.has_value());
  EXPECT_EQ(scene->weight, 100);
  EXPECT_EQ(scene->last_seen, 99.0);
  EXPECT_EQ(db.FindScene(RobotId{"r1"}, 50.0), first);
  EXPECT_EQ(db.LastCaptureTime(RobotId{"r1"}), 99.0);

  PlaceDatabase storing(StoringEveryFrame());
  for (int t = 0; t < 100; ++t) Submit(storing, View(place_a_, 0, 8), "r1", t);
  EXPECT_EQ(storing.stats().scenes, 100u);
}

// Only a close re-observation of the robot's own newest scenes is
// rehearsed: a view that shares 2 of 6 objects is stored, and so is another
// robot's frame of the same view.
TEST_F(PlaceDatabaseTest, AMovedViewAndAnotherRobotAreStored) {
  PlaceDatabase db(PlaceDatabaseOptions{});
  Submit(db, View(place_a_, 0, 6), "r1", 0.0);
  EXPECT_FALSE(Submit(db, View(place_a_, 4, 6), "r1", 10.0).rehearsal.has_value()) << "4 of 6 objects new";
  EXPECT_FALSE(Submit(db, View(place_a_, 4, 6), "r2", 11.0).rehearsal.has_value()) << "another robot";
  EXPECT_EQ(db.stats().scenes, 3u);
  EXPECT_EQ(db.stats().rehearsals, 0u);
}

// A rehearsed frame at a revisited place still reports the loop (onto the
// earlier visit, without object pairs: its own objects are not kept).
TEST_F(PlaceDatabaseTest, ARehearsedFrameStillReportsItsLoop) {
  PlaceDatabase db(PlaceDatabaseOptions{});
  Submit(db, View(place_a_, 0, 6), "r1", 0.0);
  Submit(db, View(place_a_, 4, 6), "r1", 10.0);
  Submit(db, View(place_b_, 0, 6), "r1", 100.0);
  Submit(db, View(place_b_, 4, 6), "r1", 110.0);
  EXPECT_EQ(db.stats().scenes, 4u);
  const Decision back = Submit(db, View(place_a_, 4, 6), "r1", 200.0);
  ASSERT_FALSE(back.rehearsal.has_value());
  ASSERT_FALSE(back.new_place());
  const Decision again = Submit(db, View(place_a_, 4, 6), "r1", 201.0);
  ASSERT_TRUE(again.rehearsal.has_value());
  EXPECT_EQ(again.rehearsal->into, back.scene.id);
  ASSERT_FALSE(again.new_place());
  for (const Loop& loop : again.loops) {
    EXPECT_LE(loop.scene.value, 2) << "a loop onto another place";
    EXPECT_TRUE(loop.pairs.empty());
  }
}

// A rebuild knows the rehearsed frames again (a resend is recognised).
TEST_F(PlaceDatabaseTest, RestoredRehearsalsAreFoundByCaptureTime) {
  PlaceDatabase db(PlaceDatabaseOptions{});
  const Decision first = Submit(db, View(place_a_, 0, 8), "r1", 0.0);
  ASSERT_TRUE(Submit(db, View(place_a_, 0, 8), "r1", 1.0).rehearsal.has_value());
  PlaceDatabase rebuilt(PlaceDatabaseOptions{});
  rebuilt.Restore(first);
  rebuilt.RestoreRehearsal(RobotId{"r1"}, 1.0, first.scene.id);
  EXPECT_EQ(rebuilt.FindScene(RobotId{"r1"}, 1.0), first.scene.id);
  EXPECT_EQ(rebuilt.LastCaptureTime(RobotId{"r1"}), 1.0);
  EXPECT_EQ(rebuilt.stats().rehearsals, 1u);
  EXPECT_EQ(rebuilt.stats().scenes, 1u);
}

TEST(PlaceDatabaseOptionsTest, DefaultsAreValidAndBadValuesAreNot) {
  EXPECT_TRUE(PlaceDatabaseOptions{}.Validate().ok());
  PlaceDatabaseOptions bad;
  bad.min_matched_fraction = 0.0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = PlaceDatabaseOptions{};
  bad.recent_frames = 0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = PlaceDatabaseOptions{};
  bad.index.count_window = 1.5;
  EXPECT_FALSE(bad.Validate().ok());
  bad = PlaceDatabaseOptions{};
  bad.arena.chunk_bytes = 4096;
  EXPECT_FALSE(bad.Validate().ok());
  bad = PlaceDatabaseOptions{};
  bad.rehearsal.min_overlap = 0.0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = PlaceDatabaseOptions{};
  bad.rehearsal.recent = bad.recent_frames + 1;  // overlaps are measured with the recent frames only
  EXPECT_FALSE(bad.Validate().ok());
  bad = PlaceDatabaseOptions{};
  bad.temporal.gain = -1.0;  // support would lower a supported loop's score
  EXPECT_FALSE(bad.Validate().ok());
  bad.temporal.gain = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace placerec
