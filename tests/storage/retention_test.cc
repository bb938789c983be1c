// Retention and forgetting through the real store, on fleet's frames (two
// robots; bravo comes back to the facade alpha walked): evictions keep the
// bound, reuse the descriptor file's space and leave an index equal to a
// rebuild of what storage kept; an operator's forget by robot and by time
// range deletes the scenes and every loop they were an end of; a frame
// decided before a forget is stored without what it said of the forgotten.
#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "core/sequence.h"
#include "storage/retention.h"
#include "storage/store.h"
#include "tests/storage/store_test_support.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

struct Frames {
  std::vector<SequenceFrame> frames;
  std::vector<SceneDescription> described;
};

// fleet's frames through the pipeline, once for the whole suite.
const Frames& Fleet() {
  static const Frames fleet = [] {
    Frames f;
    Result<std::vector<SequenceFrame>> frames =
        ReadSequence(*testing::DataRoot() + "/strecha-768/fleet/sequence.txt");
    if (!frames.ok()) return f;
    Pipeline pipeline(PipelineOptions{});
    for (const SequenceFrame& frame : *frames) {
      Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(frame.path));
      if (!scene.ok()) return Frames{};
      f.frames.push_back(frame);
      f.described.push_back(std::move(*scene));
    }
    return f;
  }();
  return fleet;
}

class StoreRetentionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PLACEREC_REQUIRE_DATA();
    ASSERT_EQ(Fleet().frames.size(), 66u);
    path_ = temp_.File("placerec.db");
    store_ = testing::OpenStore(testing::OptionsAt(path_));
    ASSERT_NE(store_, nullptr);
  }

  // Decides, stores and applies frame i; then enforces retention, if given.
  void Run(PlaceDatabase& db, std::size_t i, SceneRetention* retention = nullptr) {
    const SequenceFrame& frame = Fleet().frames[i];
    Result<Decision> decision = db.Decide(Fleet().described[i], frame.robot, frame.time);
    ASSERT_TRUE(decision.ok()) << decision.status().ToString();
    Result<FrameWritten> written = store_->WriteFrame(FrameRecord{*decision, 1.7e9 + frame.time, {}});
    ASSERT_TRUE(written.ok()) << written.status().ToString();
    db.Apply(*decision);
    if (retention != nullptr) {
      ASSERT_TRUE(retention->Enforce().ok());
    }
  }

  // A database rebuilt from the store equals `live`: scenes, landmarks, queries, the next decision.
  void ExpectRebuildEquals(PlaceDatabase& live, const PlaceDatabaseOptions& options, std::size_t next) {
    PlaceDatabase rebuilt(options);
    Result<RebuildReport> report = RebuildIndex(*store_, rebuilt);
    ASSERT_TRUE(report.ok()) << report.status().ToString();
    const PlaceDatabaseStats a = live.stats();
    const PlaceDatabaseStats b = rebuilt.stats();
    EXPECT_EQ(b.scenes, a.scenes);
    EXPECT_EQ(b.objects, a.objects);
    EXPECT_EQ(b.landmarks, a.landmarks);
    EXPECT_EQ(b.robots, a.robots);
    EXPECT_EQ(b.rehearsals, a.rehearsals);
    EXPECT_EQ(b.memory_bytes, a.memory_bytes);
    for (std::size_t i = 0; i < next; ++i) {
      const std::optional<SceneId> id = live.FindScene(Fleet().frames[i].robot, Fleet().frames[i].time);
      EXPECT_EQ(rebuilt.FindScene(Fleet().frames[i].robot, Fleet().frames[i].time), id) << "frame " << i;
      if (id) testing::ExpectSameScene(*live.GetScene(*id), *rebuilt.GetScene(*id));
    }
    for (const std::size_t q : {std::size_t{3}, std::size_t{30}, next}) {
      Result<std::vector<Loop>> x = live.Query(Fleet().described[q], 5);
      Result<std::vector<Loop>> y = rebuilt.Query(Fleet().described[q], 5);
      ASSERT_TRUE(x.ok() && y.ok());
      ASSERT_EQ(x->size(), y->size()) << "query with frame " << q;
      for (std::size_t k = 0; k < x->size(); ++k) testing::ExpectSameLoop((*x)[k], (*y)[k]);
    }
    const SequenceFrame& frame = Fleet().frames[next];
    Result<Decision> x = live.Decide(Fleet().described[next], frame.robot, frame.time);
    Result<Decision> y = rebuilt.Decide(Fleet().described[next], frame.robot, frame.time);
    ASSERT_TRUE(x.ok() && y.ok());
    testing::ExpectSameDecision(*x, *y);
  }

  // Every listed loop's two scenes are stored.
  void ExpectNoDanglingLoop() {
    LoopFilter all;
    all.limit = 10000;
    Result<std::vector<LoopRecord>> loops = store_->ListLoops(all);
    ASSERT_TRUE(loops.ok());
    for (const LoopRecord& loop : *loops) {
      EXPECT_TRUE(store_->GetScene(loop.query_scene).ok()) << "loop " << loop.id;
      EXPECT_TRUE(store_->GetScene(loop.loop.scene).ok()) << "loop " << loop.id;
    }
  }

  testing::TempDir temp_;
  std::string path_;
  std::unique_ptr<Store> store_;
};

TEST_F(StoreRetentionTest, EvictionsHoldTheBoundReuseTheFileAndEqualARebuild) {
  PlaceDatabaseOptions options;
  options.retention.max_scenes = 16;
  options.retention.loop_protection_s = 20.0;  // two frames of a robot
  PlaceDatabase live(options);
  SceneRetention retention(live, *store_);
  const std::size_t held_out = Fleet().frames.size() - 1;
  std::int64_t file_bytes_at_first_eviction = 0;
  for (std::size_t i = 0; i < held_out; ++i) {
    ASSERT_NO_FATAL_FAILURE(Run(live, i, &retention));
    Result<StoreCounts> counts = store_->Counts();
    ASSERT_TRUE(counts.ok());
    ASSERT_EQ(counts->scenes, static_cast<std::int64_t>(live.stats().scenes)) << "frame " << i;
    if (file_bytes_at_first_eviction == 0 && retention.counts().evictions > 0) {
      file_bytes_at_first_eviction = counts->descriptor_file_bytes;
    }
  }
  const SceneRetention::Counts counts = retention.counts();
  EXPECT_GT(counts.evicted_scenes, 30);
  EXPECT_LE(live.stats().scenes, 16u);
  EXPECT_EQ(live.stats().removed_scenes, static_cast<std::size_t>(counts.evicted_scenes));
  // 65 frames' descriptors in the room of about 17: without reuse the file would grow 3-4x past the first eviction.
  Result<StoreCounts> end = store_->Counts();
  ASSERT_TRUE(end.ok());
  EXPECT_LT(end->descriptor_file_bytes, file_bytes_at_first_eviction * 3 / 2)
      << "first eviction at " << file_bytes_at_first_eviction;
  ExpectNoDanglingLoop();
  ExpectRebuildEquals(live, options, held_out);
}

TEST_F(StoreRetentionTest, ForgetByRobotAndByTimeRangeDeletesTheirScenesAndLoops) {
  PlaceDatabaseOptions options;
  PlaceDatabase live(options);
  const std::size_t held_out = Fleet().frames.size() - 1;
  for (std::size_t i = 0; i < held_out; ++i) ASSERT_NO_FATAL_FAILURE(Run(live, i));
  SceneRetention retention(live, *store_);
  Result<StoreCounts> before = store_->Counts();
  ASSERT_TRUE(before.ok());

  // Selections that name everything, or nothing sensible, are refused and change nothing.
  EXPECT_EQ(retention.Forget(SceneSelection{}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(retention.Forget(SceneSelection{RobotId{""}}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(retention.Forget(SceneSelection{std::nullopt, 50.0, 50.0}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->Counts()->scenes, before->scenes);

  const RobotId alpha{"alpha"};
  LoopFilter alpha_loops;
  alpha_loops.robot = alpha;
  alpha_loops.limit = 10000;
  ASSERT_FALSE(store_->ListLoops(alpha_loops)->empty()) << "fleet has loops with alpha's scenes";
  Result<ScenesDeleted> gone = retention.Forget(SceneSelection{alpha});
  ASSERT_TRUE(gone.ok()) << gone.status().ToString();
  EXPECT_FALSE(gone->scenes.empty());
  EXPECT_FALSE(gone->loops.empty());
  EXPECT_TRUE(store_->ListScenes(alpha, SceneId{0}, 1000)->empty());
  EXPECT_TRUE(store_->ListLoops(alpha_loops)->empty());
  EXPECT_FALSE(live.LastCaptureTime(alpha).has_value());
  EXPECT_EQ(live.stats().robots, 1u);
  EXPECT_EQ(store_->Counts()->scenes, before->scenes - static_cast<std::int64_t>(gone->scenes.size()));
  EXPECT_EQ(retention.Forget(SceneSelection{alpha}).value().scenes.size(), 0u);  // nothing left to forget

  // bravo's scenes captured in [100, 200).
  Result<ScenesDeleted> range = retention.Forget(SceneSelection{std::nullopt, 100.0, 200.0});
  ASSERT_TRUE(range.ok()) << range.status().ToString();
  EXPECT_EQ(range->scenes.size(), 10u);  // bravo at 105, 115, ..., 195
  for (const SceneId id : range->scenes) {
    EXPECT_FALSE(live.GetScene(id).has_value());
    EXPECT_EQ(store_->GetScene(id).status().code(), StatusCode::kNotFound);
  }
  EXPECT_EQ(retention.counts().forgotten_scenes, static_cast<std::int64_t>(gone->scenes.size() + 10));
  ExpectNoDanglingLoop();
  ExpectRebuildEquals(live, options, held_out);
}

// bravo's first view of the facade is decided while alpha's scenes of it
// are stored; alpha is forgotten before the frame's write.
TEST_F(StoreRetentionTest, AFrameDecidedBeforeAForgetIsStoredWithoutWhatItSaidOfTheForgotten) {
  PlaceDatabaseOptions options;
  PlaceDatabase live(options);
  SceneRetention retention(live, *store_);
  std::size_t i = 0;
  std::optional<Decision> crossing;
  for (; i + 1 < Fleet().frames.size(); ++i) {
    const SequenceFrame& frame = Fleet().frames[i];
    Result<Decision> d = live.Decide(Fleet().described[i], frame.robot, frame.time);
    ASSERT_TRUE(d.ok());
    const bool onto_alpha = std::any_of(d->loops.begin(), d->loops.end(),
                                        [](const Loop& l) { return l.robot.value == "alpha"; });
    if (frame.robot.value == "bravo" && onto_alpha) {
      crossing = std::move(*d);
      break;
    }
    ASSERT_TRUE(store_->WriteFrame(FrameRecord{*d, 1.7e9 + frame.time, {}}).ok());
    live.Apply(*d);
  }
  ASSERT_TRUE(crossing.has_value()) << "bravo never closed a loop onto alpha's facade";
  ASSERT_TRUE(retention.Forget(SceneSelection{RobotId{"alpha"}}).ok());
  Result<FrameWritten> written = store_->WriteFrame(FrameRecord{*crossing, 1.7e9 + crossing->scene.capture_time, {}});
  ASSERT_TRUE(written.ok()) << written.status().ToString();
  for (const LoopRecord& loop : written->loops) EXPECT_NE(loop.loop.robot.value, "alpha");
  live.Apply(*crossing);
  ExpectNoDanglingLoop();
  ExpectRebuildEquals(live, options, i + 1);
}

}  // namespace
}  // namespace placerec
