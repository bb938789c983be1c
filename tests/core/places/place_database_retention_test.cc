// Forgetting and retention in the place database: removed scenes leave the
// landmarks (a founder's landmark lives on in its next member), a removal
// equals a rebuild that never had the scenes, a decision taken before a
// removal applies cleanly after it, and the eviction order follows
// RetentionOptions (weight among the least recently matched, a robot's
// newest scenes and recent loops protected).
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "tests/core/places/synthetic_scenes.h"

namespace placerec {
namespace {

class RetentionTest : public ::testing::Test {
 protected:
  RetentionTest() : rng_(7) {
    for (auto* place : {&a_, &b_, &c_, &d_}) {
      for (int i = 0; i < 12; ++i) place->push_back(RandomObject(rng_, 30 + i));
    }
  }

  SceneDescription View(const std::vector<SalientObject>& place, int first, int count) {
    return ViewOf(place, first, count, rng_);
  }

  Decision Submit(PlaceDatabase& db, const SceneDescription& scene, const std::string& robot, double t) {
    return DecideAndApply(db, scene, robot, t);
  }

  // recent_frames 1: only each robot's newest scene is spared as recent.
  static PlaceDatabaseOptions LoopOptions(std::size_t max_scenes) {
    PlaceDatabaseOptions options = StoringEveryFrame();
    options.recent_frames = 1;
    options.rehearsal.recent = 1;
    options.retention.max_scenes = max_scenes;
    options.retention.loop_protection_s = 1000.0;
    return options;
  }

  struct Visit {
    SceneId a0, a1, b0, b1;
    Decision back;  // at 200 s, closing loops onto both views of A
  };
  // r1 sees A twice, B twice, then A again.
  Visit VisitATwice(PlaceDatabase& db) {
    Visit v;
    v.a0 = Submit(db, View(a_, 0, 8), "r1", 0.0).scene.id;
    v.a1 = Submit(db, View(a_, 1, 8), "r1", 10.0).scene.id;
    v.b0 = Submit(db, View(b_, 0, 8), "r1", 100.0).scene.id;
    v.b1 = Submit(db, View(b_, 1, 8), "r1", 110.0).scene.id;
    v.back = Submit(db, View(a_, 1, 8), "r1", 200.0);
    EXPECT_EQ(v.back.loops.size(), 2u);
    for (const Loop& loop : v.back.loops) EXPECT_TRUE(loop.scene == v.a0 || loop.scene == v.a1);
    return v;
  }

  std::mt19937 rng_;
  std::vector<SalientObject> a_, b_, c_, d_;
};

TEST_F(RetentionTest, RemovingEverySceneLeavesAnEmptyDatabase) {
  PlaceDatabase db(StoringEveryFrame());
  std::vector<SceneId> ids;
  for (int f = 0; f < 4; ++f) ids.push_back(Submit(db, View(a_, f, 8), "r1", 10.0 * f).scene.id);
  ASSERT_GT(db.stats().landmarks, 0u);
  const std::size_t empty_bytes = PlaceDatabase(StoringEveryFrame()).memory_bytes();
  const Removal removal = db.Remove(ids);
  EXPECT_EQ(removal.scenes, ids);
  EXPECT_EQ(db.stats().scenes, 0u);
  EXPECT_EQ(db.stats().landmarks, 0u);
  EXPECT_EQ(db.stats().robots, 0u);
  EXPECT_EQ(db.stats().removed_scenes, 4u);
  EXPECT_EQ(db.memory_bytes(), empty_bytes);
  EXPECT_FALSE(db.LastCaptureTime(RobotId{"r1"}).has_value());
  EXPECT_FALSE(db.GetScene(ids[0]).has_value());
  Result<std::vector<Loop>> ranked = db.Query(View(a_, 1, 8), 5);
  ASSERT_TRUE(ranked.ok());
  EXPECT_TRUE(ranked->empty());
  EXPECT_TRUE(db.Remove(ids).scenes.empty());  // unknown ids are ignored
}

// The founder of the first landmarks goes; its landmarks live on in their
// next members, the place is still found, and the live database answers as
// one rebuilt from the decisions without the removed scene.
TEST_F(RetentionTest, AFoundersLandmarksLiveOnAndEqualARebuildWithoutIt) {
  PlaceDatabase live(StoringEveryFrame());
  std::vector<Decision> stored;
  stored.push_back(Submit(live, View(a_, 0, 8), "r1", 0.0));
  stored.push_back(Submit(live, View(a_, 1, 8), "r1", 10.0));
  stored.push_back(Submit(live, View(a_, 2, 8), "r1", 20.0));
  stored.push_back(Submit(live, View(b_, 0, 8), "r1", 100.0));
  stored.push_back(Submit(live, View(b_, 1, 8), "r1", 110.0));
  const std::size_t landmarks = live.stats().landmarks;
  const Removal removal = live.Remove(std::vector<SceneId>{stored[0].scene.id});
  ASSERT_EQ(removal.scenes.size(), 1u);
  EXPECT_EQ(removal.landmarks_removed, 0u);  // every landmark of scene 1 has members in scenes 2-3
  EXPECT_EQ(live.stats().landmarks, landmarks);

  PlaceDatabase rebuilt(StoringEveryFrame());
  for (std::size_t i = 1; i < stored.size(); ++i) rebuilt.Restore(stored[i]);
  EXPECT_EQ(rebuilt.stats().scenes, live.stats().scenes);
  EXPECT_EQ(rebuilt.stats().landmarks, live.stats().landmarks);
  EXPECT_EQ(rebuilt.stats().descriptors, live.stats().descriptors);
  EXPECT_EQ(rebuilt.memory_bytes(), live.memory_bytes());

  const SceneDescription back = View(a_, 2, 8);
  Result<Decision> a = live.Decide(back, RobotId{"r1"}, 300.0);
  Result<Decision> b = rebuilt.Decide(back, RobotId{"r1"}, 300.0);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_FALSE(a->new_place()) << "the place of the removed founder is still found";
  ASSERT_EQ(a->loops.size(), b->loops.size());
  for (std::size_t i = 0; i < a->loops.size(); ++i) {
    EXPECT_EQ(a->loops[i].scene, b->loops[i].scene);
    EXPECT_NE(a->loops[i].scene, stored[0].scene.id);
    EXPECT_DOUBLE_EQ(a->loops[i].score, b->loops[i].score);
  }
  EXPECT_EQ(a->landmark_of, b->landmark_of);
}

// A decision taken while a scene it refers to was still there, applied
// after the scene was removed (an eviction committed between the two).
TEST_F(RetentionTest, ADecisionAppliedAfterARemovalSkipsTheRemovedScene) {
  PlaceDatabase db(StoringEveryFrame());
  const Decision first = Submit(db, View(a_, 0, 8), "r1", 0.0);
  Result<Decision> second = db.Decide(View(a_, 1, 8), RobotId{"r1"}, 10.0);
  ASSERT_TRUE(second.ok());
  ASSERT_FALSE(second->promoted.empty());  // it promotes the first frame's objects
  db.Remove(std::vector<SceneId>{first.scene.id});
  db.Apply(*second);
  EXPECT_EQ(db.stats().scenes, 1u);
  // Its index objects joined landmarks whose founders are gone: they stand for them now.
  EXPECT_GT(db.stats().landmarks, 0u);
  const Decision third = Submit(db, View(a_, 2, 8), "r1", 20.0);
  EXPECT_GT(third.stats.landmark_matches, 0);
}

// A stored scene of r1 at time t with weight w, as a rebuild restores it.
Decision StoredAt(const SceneDescription& view, SceneId id, double t, int weight) {
  Decision d;
  d.scene = ToStoredScene(view, RobotId{"r1"}, t);
  d.scene.id = id;
  d.scene.weight = weight;
  d.index_object.assign(d.scene.objects.size(), false);
  return d;
}

// r1's A (weight 2, from a rehearsal), then B, C and D. recent_frames 1:
// only each robot's newest scene is protected as recent.
TEST_F(RetentionTest, EvictionTakesTheLightestOfTheLeastRecentlyMatched) {
  PlaceDatabaseOptions options;
  options.recent_frames = 1;
  options.rehearsal.recent = 1;
  options.retention.max_scenes = 2;
  PlaceDatabaseOptions oldest_first = options;
  oldest_first.retention.pool = 1;
  PlaceDatabase db(options);
  PlaceDatabase db_oldest(oldest_first);
  const std::vector<SceneDescription> views = {View(a_, 0, 8), View(b_, 0, 8), View(c_, 0, 8), View(d_, 0, 8)};
  for (int i = 0; i < 4; ++i) {
    const Decision d = StoredAt(views[static_cast<std::size_t>(i)], SceneId{i + 1}, 10.0 * i, i == 0 ? 2 : 1);
    db.Restore(d);
    db_oldest.Restore(d);
  }
  // Over by two: A is the least recently matched but the heaviest, so B and C go; D is r1's newest.
  EXPECT_EQ(db.SelectEvictions(), (std::vector<SceneId>{SceneId{2}, SceneId{3}}));
  EXPECT_EQ(db_oldest.SelectEvictions(), (std::vector<SceneId>{SceneId{1}, SceneId{2}}));
  EXPECT_EQ(db.stats().scenes, 4u);  // selecting changes nothing

  PlaceDatabaseOptions by_bytes = options;
  by_bytes.retention.max_scenes = 0;
  by_bytes.retention.max_index_bytes = db.memory_bytes() - 1;
  PlaceDatabase db_bytes(by_bytes);
  for (int i = 0; i < 4; ++i) db_bytes.Restore(StoredAt(views[static_cast<std::size_t>(i)], SceneId{i + 1}, 10.0 * i, 1));
  EXPECT_EQ(db_bytes.SelectEvictions(), (std::vector<SceneId>{SceneId{1}}));  // one scene frees enough
  EXPECT_TRUE(PlaceDatabase(StoringEveryFrame()).SelectEvictions().empty());  // retention off
}

// r1 sees A, B and A again (a loop): the loop's scenes are kept for
// loop_protection_s of capture time, then they may go like the others.
TEST_F(RetentionTest, ARecentLoopProtectsItsScenesUntilItAges) {
  PlaceDatabase db(LoopOptions(3));
  const auto [a0, a1, b0, b1, back] = VisitATwice(db);
  // Five scenes, three allowed: the loops' ends are kept (and `back` is r1's newest).
  EXPECT_EQ(db.SelectEvictions(), (std::vector<SceneId>{b0, b1}));

  // r2 goes on 2,000 s later: the loops have aged, so their scenes go like
  // any other. B (matched at 100-110) before A (matched by the loop at
  // 200); once b0 is chosen, b1 alone holds B's landmarks while a0 shares
  // A's with a1, so a0 goes next (the path is thinned), then b1.
  Submit(db, View(c_, 0, 8), "r2", 2200.0);
  EXPECT_EQ(db.SelectEvictions(), (std::vector<SceneId>{b0, a0, b1}));
  PlaceDatabaseOptions oldest = LoopOptions(3);
  oldest.retention.prefer_redundant = false;
  PlaceDatabase db_oldest(oldest);
  VisitATwice(db_oldest);
  Submit(db_oldest, View(c_, 0, 8), "r2", 2200.0);
  EXPECT_EQ(db_oldest.SelectEvictions(), (std::vector<SceneId>{b0, b1, a0}));  // least recently matched only
}

// The same frames with room for one scene: once the unprotected scenes are
// gone the limit wins over loop protection; the robot's newest scene stays.
TEST_F(RetentionTest, TheLimitWinsOverLoopProtectionButNeverEvictsARobotsNewestScenes) {
  PlaceDatabase db(LoopOptions(1));
  const auto [a0, a1, b0, b1, back] = VisitATwice(db);
  EXPECT_EQ(db.SelectEvictions(), (std::vector<SceneId>{b0, b1, a0, a1}));
}

}  // namespace
}  // namespace placerec
