// The SQLite store on real files, its records: every record type written
// and read back exactly (ForEachDecision, GetScene, ListScenes, ListLoops,
// ListRobots, Counts), a rehearsed frame's rows, and bad input refused with
// nothing written. The writer itself (group commit, queue, locks, Flush,
// the WAL) is sqlite_store_writer_test.cc. SQLite's memory as GetStats
// reports it (SqliteMemoryBytes).
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "storage/sqlite_memory.h"
#include "storage/store.h"
#include "tests/storage/store_test_support.h"

namespace placerec {
namespace {

using testing::FakeJpeg;
using testing::FoundingDecision;
using testing::OpenStore;
using testing::OptionsAt;
using testing::PlainDecision;
using testing::RandomScene;
using testing::ReadAll;
using testing::TempDir;

class SqliteStoreTest : public ::testing::Test {
 protected:
  std::string path() const { return dir_.File("placerec.db"); }

  // Three frames holding every kind of record: a first frame (one object
  // without descriptors), a frame with index objects, two promotions, a
  // landmark founded and one joined, and a thumbnail; another robot's frame
  // joining a landmark with two loops.
  std::vector<FrameRecord> RoundTripFrames() {
    StoredScene s1 = RandomScene(SceneId{1}, "r1", 0.0, 3, 9, rng_);
    s1.objects.emplace_back();  // no descriptors: a zero-length blob
    FrameRecord f1{PlainDecision(std::move(s1)), 1000.5, {}};

    Decision d2 = PlainDecision(RandomScene(SceneId{2}, "r1", 10.0, 3, 12, rng_));
    d2.index_object = {true, true, false};
    d2.promoted = {ObjectKey{SceneId{1}, 0}, ObjectKey{SceneId{1}, 2}};
    d2.landmark_of = {{{SceneId{1}, 0}, {SceneId{1}, 0}},
                      {{SceneId{1}, 2}, {SceneId{1}, 2}},
                      {{SceneId{2}, 0}, {SceneId{1}, 0}},
                      {{SceneId{2}, 1}, {SceneId{2}, 1}}};
    FrameRecord f2{d2, 1010.0, FakeJpeg(2000, 7)};

    Decision d3 = PlainDecision(RandomScene(SceneId{3}, "r2", 100.0, 2, 20, rng_));
    d3.index_object = {true, false};
    d3.landmark_of = {{{SceneId{3}, 0}, {SceneId{2}, 1}}};
    d3.loops = {Loop{SceneId{1}, RobotId{"r1"}, 0.0, 0.5, {{0, 1, 5}, {1, 0, 3}}, 25},
                Loop{SceneId{2}, RobotId{"r1"}, 10.0, 0.25, {{1, 2, 4}}, -1}};
    FrameRecord f3{d3, 1100.0, {}};
    return {f1, f2, f3};
  }

  TempDir dir_;
  std::mt19937 rng_{7};
};

TEST_F(SqliteStoreTest, EveryRecordTypeRoundTripsExactly) {
  const std::vector<FrameRecord> frames = RoundTripFrames();
  {
    std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
    ASSERT_NE(store, nullptr);
    for (const FrameRecord& f : frames) {
      Result<FrameWritten> written = store->WriteFrame(f);
      ASSERT_TRUE(written.ok()) << written.status().ToString();
      ASSERT_EQ(written->loops.size(), f.decision.loops.size());
      EXPECT_EQ(written->frames_in_transaction, 1);
    }
    const std::vector<Decision> read = ReadAll(*store);
    ASSERT_EQ(read.size(), frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) testing::ExpectSameDecision(frames[i].decision, read[i]);
  }
  // And again from the file after a close.
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  const std::vector<Decision> read = ReadAll(*store);
  ASSERT_EQ(read.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) testing::ExpectSameDecision(frames[i].decision, read[i]);
}

// A rehearsed frame (Decision::rehearsal) stores no scene: its scene gains
// weight and last-seen time, a rehearsals row names it, and its loop is
// stored onto that scene; a bad rehearsal is refused and writes nothing.
TEST_F(SqliteStoreTest, ARehearsedFrameStrengthensItsSceneAndABadOneWritesNothing) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->WriteFrame(FrameRecord{PlainDecision(RandomScene(SceneId{1}, "r1", 0.0, 3, 9, rng_)), 1.0, {}}).ok());
  ASSERT_TRUE(store->WriteFrame(FrameRecord{PlainDecision(RandomScene(SceneId{2}, "r2", 5.0, 3, 9, rng_)), 2.0, {}}).ok());
  const auto rehearsal = [&](SceneId id, const std::string& robot, double t, SceneId into) {
    Decision d = PlainDecision(RandomScene(id, robot, t, 3, 9, rng_));
    d.rehearsal = Decision::Rehearsal{into, 0.8};
    return d;
  };
  Decision good = rehearsal(SceneId{3}, "r1", 90.0, SceneId{1});
  good.loops = {Loop{SceneId{2}, RobotId{"r2"}, 5.0, 0.3, {}, 20}};
  Result<FrameWritten> written = store->WriteFrame(FrameRecord{good, 3.0, FakeJpeg(100, 1)});
  ASSERT_TRUE(written.ok()) << written.status().ToString();
  ASSERT_EQ(written->loops.size(), 1u);
  EXPECT_EQ(written->loops[0].query_scene, SceneId{1}) << "the loop stands for the scene the frame strengthened";
  EXPECT_EQ(written->loops[0].query_capture_time, 0.0);

  const StoreCounts before = *store->Counts();
  EXPECT_EQ(before.scenes, 2);
  EXPECT_EQ(before.rehearsals, 1);
  const std::vector<Decision> read = ReadAll(*store);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].scene.weight, 2);
  EXPECT_EQ(read[0].scene.last_seen, 90.0);
  ASSERT_EQ(read[0].loops.size(), 1u);
  EXPECT_EQ(read[0].loops[0].scene, SceneId{2});
  std::vector<RehearsalRecord> rehearsals;
  ASSERT_TRUE(store->ForEachRehearsal([&](const RehearsalRecord& r) {
    rehearsals.push_back(r);
    return Status::Ok();
  }).ok());
  ASSERT_EQ(rehearsals.size(), 1u);
  EXPECT_EQ(rehearsals[0].robot, RobotId{"r1"});
  EXPECT_EQ(rehearsals[0].capture_time, 90.0);
  EXPECT_EQ(rehearsals[0].into, SceneId{1});

  struct Bad {
    const char* what;
    Decision decision;
    StatusCode code;
  };
  std::vector<Bad> bad;
  bad.push_back({"into another robot's scene", rehearsal(SceneId{4}, "r1", 95.0, SceneId{2}), StatusCode::kInvalidArgument});
  bad.push_back({"into a scene not stored", rehearsal(SceneId{5}, "r1", 95.0, SceneId{3}), StatusCode::kInvalidArgument});
  bad.push_back({"the same frame again", rehearsal(SceneId{6}, "r1", 90.0, SceneId{1}), StatusCode::kAlreadyExists});
  Decision indexes = rehearsal(SceneId{7}, "r1", 95.0, SceneId{1});
  indexes.index_object[0] = true;
  indexes.landmark_of = {{{SceneId{7}, 0}, {SceneId{7}, 0}}};
  bad.push_back({"with an index object", indexes, StatusCode::kInvalidArgument});
  Decision onto_itself = rehearsal(SceneId{8}, "r1", 95.0, SceneId{1});
  onto_itself.loops = {Loop{SceneId{1}, RobotId{"r1"}, 0.0, 0.9, {}, 40}};
  bad.push_back({"a loop onto its own scene", onto_itself, StatusCode::kInvalidArgument});
  Decision pairs = rehearsal(SceneId{9}, "r1", 95.0, SceneId{1});
  pairs.loops = {Loop{SceneId{2}, RobotId{"r2"}, 5.0, 0.3, {{0, 1, 5}}, 20}};
  bad.push_back({"a loop with object pairs", pairs, StatusCode::kInvalidArgument});
  for (const Bad& b : bad) {
    const Result<FrameWritten> refused = store->WriteFrame(FrameRecord{b.decision, 4.0, {}});
    EXPECT_EQ(refused.status().code(), b.code) << b.what << ": " << refused.status().ToString();
  }
  const StoreCounts after = *store->Counts();
  EXPECT_EQ(after.scenes, before.scenes);
  EXPECT_EQ(after.rehearsals, before.rehearsals);
  EXPECT_EQ(after.loops, before.loops);
  EXPECT_EQ(ReadAll(*store)[0].scene.weight, 2);
}

TEST_F(SqliteStoreTest, WrittenLoopsComeBackWithIncreasingIds) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  const std::vector<FrameRecord> frames = RoundTripFrames();
  Result<FrameWritten> written = Status(StatusCode::kUnknown, "not written");
  for (const FrameRecord& f : frames) written = store->WriteFrame(f);
  ASSERT_TRUE(written.ok()) << written.status().ToString();
  ASSERT_EQ(written->loops.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const LoopRecord& r = written->loops[k];
    EXPECT_EQ(r.id, static_cast<std::int64_t>(k + 1));
    EXPECT_EQ(r.query_scene, SceneId{3});
    EXPECT_EQ(r.query_robot, RobotId{"r2"});
    EXPECT_EQ(r.query_capture_time, 100.0);
    EXPECT_EQ(r.found_time, 1100.0);
    testing::ExpectSameLoop(frames[2].decision.loops[k], r.loop);
  }
  Result<std::vector<LoopRecord>> listed = store->ListLoops(LoopFilter{});
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  ASSERT_EQ(listed->size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ((*listed)[k].id, written->loops[k].id);
    EXPECT_EQ((*listed)[k].query_robot, RobotId{"r2"});
    EXPECT_EQ((*listed)[k].found_time, 1100.0);
    testing::ExpectSameLoop(frames[2].decision.loops[k], (*listed)[k].loop);
  }
}

TEST_F(SqliteStoreTest, GetSceneShowsPromotionsLandmarksAndThumbnail) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  const std::vector<FrameRecord> frames = RoundTripFrames();
  for (const FrameRecord& f : frames) ASSERT_TRUE(store->WriteFrame(f).ok());

  Result<SceneDetails> first = store->GetScene(SceneId{1});
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const StoredScene& s1 = frames[0].decision.scene;
  EXPECT_EQ(first->summary.robot, RobotId{"r1"});
  EXPECT_EQ(first->summary.capture_time, 0.0);
  EXPECT_EQ(first->summary.receive_time, 1000.5);
  EXPECT_EQ(first->summary.image_size, s1.image_size);
  EXPECT_EQ(first->summary.sift_total, s1.sift_total);
  EXPECT_EQ(first->summary.object_count, 4);
  EXPECT_EQ(first->summary.stored_descriptors, 9 + 10 + 11);
  EXPECT_EQ(first->summary.index_object_count, 2);  // objects 0 and 2, promoted by scene 2
  EXPECT_FALSE(first->summary.has_thumbnail);
  EXPECT_TRUE(first->thumbnail_jpeg.empty());
  ASSERT_EQ(first->objects.size(), 4u);
  EXPECT_TRUE(first->objects[0].index_object);
  EXPECT_EQ(first->objects[0].landmark, (LandmarkId{SceneId{1}, 0}));
  EXPECT_FALSE(first->objects[1].index_object);
  EXPECT_FALSE(first->objects[1].landmark.has_value());
  EXPECT_EQ(first->objects[2].landmark, (LandmarkId{SceneId{1}, 2}));
  EXPECT_EQ(first->objects[1].bbox, s1.objects[1].bbox);
  EXPECT_EQ(first->objects[1].area, s1.objects[1].area);
  EXPECT_EQ(first->objects[1].saliency, s1.objects[1].saliency);
  EXPECT_EQ(first->objects[1].sift_count, 10);
  EXPECT_EQ(first->objects[3].sift_count, 0);

  Result<SceneDetails> second = store->GetScene(SceneId{2});
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_TRUE(second->summary.has_thumbnail);
  EXPECT_EQ(second->thumbnail_jpeg, frames[1].thumbnail_jpeg);
  EXPECT_EQ(second->summary.index_object_count, 2);
  EXPECT_EQ(second->objects[0].landmark, (LandmarkId{SceneId{1}, 0}));  // joined
  EXPECT_EQ(second->objects[1].landmark, (LandmarkId{SceneId{2}, 1}));  // founded

  EXPECT_EQ(store->GetScene(SceneId{99}).status().code(), StatusCode::kNotFound);

  Result<StoreCounts> counts = store->Counts();
  ASSERT_TRUE(counts.ok()) << counts.status().ToString();
  EXPECT_EQ(counts->robots, 2);
  EXPECT_EQ(counts->scenes, 3);
  EXPECT_EQ(counts->objects, 4 + 3 + 2);
  EXPECT_EQ(counts->index_objects, 2 + 2 + 1);
  EXPECT_EQ(counts->descriptors, (9 + 10 + 11) + (12 + 13 + 14) + (20 + 21));
  EXPECT_EQ(counts->loops, 2);
  EXPECT_GT(counts->file_bytes, 0);
  EXPECT_GT(counts->wal_bytes, 0);
}

TEST_F(SqliteStoreTest, ListsPageAndFilter) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  // Robot a: scenes 1, 3, 5; robot b: 2, 4, 6. Loops 3 -> 1, 4 -> 1, 6 -> 2.
  const std::map<int, int> loop_to = {{3, 1}, {4, 1}, {6, 2}};
  for (int id = 1; id <= 6; ++id) {
    const std::string robot = id % 2 == 1 ? "a" : "b";
    Decision d = PlainDecision(RandomScene(SceneId{id}, robot, 10.0 * id, 2, 8, rng_));
    if (const auto it = loop_to.find(id); it != loop_to.end()) {
      d.loops.push_back(Loop{SceneId{it->second}, RobotId{it->second % 2 == 1 ? "a" : "b"}, 10.0 * it->second,
                             0.5, {{0, 0, 4}}, 30});
    }
    ASSERT_TRUE(store->WriteFrame(FrameRecord{d, 100.0 + id, {}}).ok());
  }
  const auto scene_ids = [](const Result<std::vector<SceneSummary>>& r) {
    std::vector<std::int64_t> ids;
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    if (r.ok()) {
      for (const SceneSummary& s : *r) ids.push_back(s.id.value);
    }
    return ids;
  };
  EXPECT_EQ(scene_ids(store->ListScenes(RobotId{"a"}, SceneId{0}, 2)), (std::vector<std::int64_t>{1, 3}));
  EXPECT_EQ(scene_ids(store->ListScenes(RobotId{"a"}, SceneId{3}, 2)), (std::vector<std::int64_t>{5}));
  EXPECT_EQ(scene_ids(store->ListScenes(RobotId{"b"}, SceneId{0}, 100)), (std::vector<std::int64_t>{2, 4, 6}));
  EXPECT_TRUE(scene_ids(store->ListScenes(RobotId{"nobody"}, SceneId{0}, 10)).empty());
  EXPECT_EQ(store->ListScenes(RobotId{"a"}, SceneId{0}, 0).status().code(), StatusCode::kInvalidArgument);

  const auto loop_ids = [&](const LoopFilter& filter) {
    Result<std::vector<LoopRecord>> r = store->ListLoops(filter);
    std::vector<std::int64_t> ids;
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    if (r.ok()) {
      for (const LoopRecord& l : *r) ids.push_back(l.id);
    }
    return ids;
  };
  EXPECT_EQ(loop_ids(LoopFilter{}), (std::vector<std::int64_t>{1, 2, 3}));
  LoopFilter by_a;
  by_a.robot = RobotId{"a"};  // 3 -> 1 (a, a) and 4 -> 1 (b, a)
  EXPECT_EQ(loop_ids(by_a), (std::vector<std::int64_t>{1, 2}));
  LoopFilter by_b;
  by_b.robot = RobotId{"b"};
  EXPECT_EQ(loop_ids(by_b), (std::vector<std::int64_t>{2, 3}));
  LoopFilter window;
  window.since = 104.0;  // found_time is the frame's receive time, 100 + id
  window.until = 106.0;
  EXPECT_EQ(loop_ids(window), (std::vector<std::int64_t>{2}));
  LoopFilter page;
  page.after_id = 1;
  page.limit = 1;
  EXPECT_EQ(loop_ids(page), (std::vector<std::int64_t>{2}));
  LoopFilter nobody;
  nobody.robot = RobotId{"nobody"};
  EXPECT_TRUE(loop_ids(nobody).empty());
  LoopFilter of_scene;
  of_scene.scene = SceneId{1};  // the earlier end of 3 -> 1 and 4 -> 1
  EXPECT_EQ(loop_ids(of_scene), (std::vector<std::int64_t>{1, 2}));
  of_scene.scene = SceneId{6};  // the closing end of 6 -> 2
  EXPECT_EQ(loop_ids(of_scene), (std::vector<std::int64_t>{3}));
  of_scene.scene = SceneId{5};
  EXPECT_TRUE(loop_ids(of_scene).empty());
  LoopFilter newest;
  newest.newest_first = true;
  newest.limit = 2;
  EXPECT_EQ(loop_ids(newest), (std::vector<std::int64_t>{3, 2}));
  newest.after_id = 2;
  EXPECT_EQ(loop_ids(newest), (std::vector<std::int64_t>{3}));
  LoopFilter bad;
  bad.limit = 0;
  EXPECT_EQ(store->ListLoops(bad).status().code(), StatusCode::kInvalidArgument);
  bad = LoopFilter{};
  bad.since = std::nan("");
  EXPECT_EQ(store->ListLoops(bad).status().code(), StatusCode::kInvalidArgument);
  bad = LoopFilter{};
  bad.scene = SceneId{0};
  EXPECT_EQ(store->ListLoops(bad).status().code(), StatusCode::kInvalidArgument);

  // Robots: a has scenes 1, 3, 5 (latest at 50 s) and loops 1, 2; b has 2, 4, 6 and loops 2, 3.
  Result<std::vector<RobotSummary>> robots = store->ListRobots(100);
  ASSERT_TRUE(robots.ok()) << robots.status().ToString();
  ASSERT_EQ(robots->size(), 2u);
  EXPECT_EQ((*robots)[0].robot, RobotId{"a"});
  EXPECT_EQ((*robots)[0].scenes, 3);
  EXPECT_DOUBLE_EQ((*robots)[0].last_capture_time, 50.0);
  EXPECT_EQ((*robots)[0].loops, 2);
  EXPECT_EQ((*robots)[1].robot, RobotId{"b"});
  EXPECT_EQ((*robots)[1].scenes, 3);
  EXPECT_DOUBLE_EQ((*robots)[1].last_capture_time, 60.0);
  EXPECT_EQ((*robots)[1].loops, 2);
  Result<std::vector<RobotSummary>> first = store->ListRobots(1);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->size(), 1u);
  EXPECT_EQ(store->ListRobots(0).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(SqliteStoreTest, BadInputIsRefusedAndWritesNothing) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  const std::vector<FrameRecord> frames = RoundTripFrames();
  ASSERT_TRUE(store->WriteFrame(frames[0]).ok());
  Result<StoreCounts> before = store->Counts();
  ASSERT_TRUE(before.ok());

  const auto expect_refused = [&](FrameRecord frame, StatusCode code, const std::string& says) {
    Result<FrameWritten> r = store->WriteFrame(std::move(frame));
    EXPECT_EQ(r.status().code(), code) << r.status().ToString();
    EXPECT_NE(r.status().message().find(says), std::string::npos) << r.status().message();
  };
  const auto fresh = [&](int id) {
    return FrameRecord{PlainDecision(RandomScene(SceneId{id}, "r1", 5.0, 2, 8, rng_)), 1.0, {}};
  };

  expect_refused(frames[0], StatusCode::kAlreadyExists, "scene 1 is already stored");
  FrameRecord f = fresh(2);
  f.decision.scene.objects[0].descriptors.convertTo(f.decision.scene.objects[0].descriptors, CV_32F);
  expect_refused(f, StatusCode::kInvalidArgument, "CV_8U with 128 columns");
  f = fresh(2);
  f.decision.scene.objects[1].descriptors = cv::Mat(9, 64, CV_8U, cv::Scalar(1));
  expect_refused(f, StatusCode::kInvalidArgument, "CV_8U with 128 columns");
  f = fresh(2);
  f.decision.scene.objects[1].keypoints.pop_back();
  expect_refused(f, StatusCode::kInvalidArgument, "keypoints for");
  f = fresh(2);
  f.decision.index_object.push_back(false);
  expect_refused(f, StatusCode::kInvalidArgument, "index_object flags");
  f = fresh(2);
  f.decision.index_object[0] = true;
  expect_refused(f, StatusCode::kInvalidArgument, "has no landmark");
  f = fresh(2);
  f.decision.scene.robot = RobotId{""};
  expect_refused(f, StatusCode::kInvalidArgument, "robot id is empty");
  f = fresh(2);
  f.receive_time = std::nan("");
  expect_refused(f, StatusCode::kInvalidArgument, "receive time");
  f = fresh(2);
  f.thumbnail_jpeg = {'G', 'I', 'F', '8'};
  expect_refused(f, StatusCode::kInvalidArgument, "not a JPEG");
  // Refused by the database, after the frame's first rows went in: the savepoint takes them out.
  f = fresh(2);
  f.decision.promoted = {ObjectKey{SceneId{1}, 50}};
  f.decision.landmark_of = {{{SceneId{1}, 50}, {SceneId{1}, 50}}};
  expect_refused(f, StatusCode::kInvalidArgument, "is not stored or is already an index object");
  f = FrameRecord{FoundingDecision(RandomScene(SceneId{2}, "r1", 5.0, 2, 8, rng_)), 1.0, {}};
  f.decision.landmark_of[1].second = LandmarkId{SceneId{1}, 1};  // stored, but founds no landmark
  expect_refused(f, StatusCode::kInvalidArgument, "not a stored object founding a landmark");
  f = fresh(2);
  f.decision.loops = {Loop{SceneId{1}, RobotId{"someone else"}, 0.0, 0.5, {}, -1}};
  expect_refused(f, StatusCode::kInvalidArgument, "robot or capture time differ");
  f = fresh(5);
  f.decision.loops = {Loop{SceneId{4}, RobotId{"r1"}, 0.0, 0.5, {}, -1}};
  expect_refused(f, StatusCode::kInvalidArgument, "the scene is not stored");

  Result<StoreCounts> after = store->Counts();
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->robots, before->robots);
  EXPECT_EQ(after->scenes, before->scenes);
  EXPECT_EQ(after->objects, before->objects);
  EXPECT_EQ(after->index_objects, before->index_objects);
  EXPECT_EQ(after->descriptors, before->descriptors);
  EXPECT_EQ(after->loops, before->loops);
  EXPECT_EQ(store->GetScene(SceneId{2}).status().code(), StatusCode::kNotFound);
  ASSERT_EQ(ReadAll(*store).size(), 1u);
  // And the store still works.
  EXPECT_TRUE(store->WriteFrame(frames[1]).ok());
  EXPECT_TRUE(store->WriteFrame(frames[2]).ok());
  EXPECT_EQ(ReadAll(*store).size(), 3u);
}

// GetStats reports SQLite's heap so that the soak can tell it from a leak:
// the writer's page cache fills as frames are written (about 1.6 kB a frame
// of these) and is given back when the store closes.
TEST_F(SqliteStoreTest, SqliteMemoryGrowsAsPagesAreWrittenAndIsGivenBackOnClose) {
  std::int64_t early = 0, late = 0;
  {
    std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
    ASSERT_NE(store, nullptr);
    for (int i = 1; i <= 2000; ++i) {
      FrameRecord frame{PlainDecision(RandomScene(SceneId{i}, "r1", i, 4, 40, rng_)), 1000.0 + i, {}};
      ASSERT_TRUE(store->WriteFrame(frame).ok());
      if (i == 100) early = storage::SqliteMemoryBytes();
    }
    late = storage::SqliteMemoryBytes();
  }
  EXPECT_GT(late, early + (1 << 20)) << "1,900 more frames' pages are in the writer's cache";
  EXPECT_LT(storage::SqliteMemoryBytes(), early) << "closing the store gives its caches back";
}

}  // namespace
}  // namespace placerec
