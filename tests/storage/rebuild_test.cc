// The rebuild through the real pipeline: castle-P30's frames run through
// Decide, WriteFrame and Apply on a live place database; another database
// rebuilt from the file must give the same answers: the same stats, every
// scene, the same Query results, and the same next decision. The first
// frames are each sent twice, a second apart (the robot stood still): the
// second is rehearsed, and the rebuild knows those frames again. The
// rebuilt database reads its descriptors from the mapped file, advised
// for random reads.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "core/sequence.h"
#include "storage/descriptor_file.h"
#include "storage/store.h"
#include "tests/process_memory_view.h"
#include "tests/storage/store_test_support.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

void ExpectSameStats(const PlaceDatabaseStats& expected, const PlaceDatabaseStats& actual) {
  EXPECT_EQ(actual.scenes, expected.scenes);
  EXPECT_EQ(actual.objects, expected.objects);
  EXPECT_EQ(actual.descriptors, expected.descriptors);
  EXPECT_EQ(actual.landmarks, expected.landmarks);
  EXPECT_EQ(actual.robots, expected.robots);
  EXPECT_EQ(actual.memory_bytes, expected.memory_bytes);
  EXPECT_EQ(actual.rehearsals, expected.rehearsals);
}

void ExpectSameLoops(const Result<std::vector<Loop>>& expected, const Result<std::vector<Loop>>& actual) {
  ASSERT_TRUE(expected.ok() && actual.ok());
  ASSERT_EQ(actual->size(), expected->size());
  for (std::size_t k = 0; k < expected->size(); ++k) testing::ExpectSameLoop((*expected)[k], (*actual)[k]);
}

TEST(RebuildTest, TheRebuiltIndexGivesTheSameAnswersAsTheOneThatRan) {
  PLACEREC_REQUIRE_DATA();
  const std::string dir = *testing::DataRoot() + "/strecha-768/castle-P30";
  Result<std::vector<SequenceFrame>> frames = ReadSequence(dir + "/sequence.txt");
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  ASSERT_GT(frames->size(), 20u);
  Pipeline pipeline(PipelineOptions{});
  std::vector<SceneDescription> described;
  for (const SequenceFrame& frame : *frames) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(frame.path));
    ASSERT_TRUE(scene.ok()) << frame.path << ": " << scene.status().ToString();
    described.push_back(std::move(*scene));
  }

  testing::TempDir temp;
  const std::string path = temp.File("placerec.db");
  PlaceDatabase live(PlaceDatabaseOptions{});
  int loops = 0;
  int promotions = 0;
  int joined = 0;
  int rehearsals = 0;
  const std::size_t held_out = described.size() - 1;  // the last frame is decided after the rebuild
  constexpr std::size_t kSentTwice = 5;                // frames 0-4, far from the held-out one's temporal history
  {
    std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(path));
    ASSERT_NE(store, nullptr);
    for (std::size_t k = 0; k < held_out + kSentTwice; ++k) {
      const std::size_t i = k < 2 * kSentTwice ? k / 2 : k - kSentTwice;
      const SequenceFrame& frame = (*frames)[i];
      const double t = frame.time + (k < 2 * kSentTwice && k % 2 == 1 ? 1.0 : 0.0);
      Result<Decision> decision = live.Decide(described[i], frame.robot, t);
      ASSERT_TRUE(decision.ok()) << decision.status().ToString();
      Result<FrameWritten> written =
          store->WriteFrame(FrameRecord{*decision, 1.7e9 + t, testing::FakeJpeg(500, 3)});
      ASSERT_TRUE(written.ok()) << written.status().ToString();
      live.Apply(*decision);
      rehearsals += decision->rehearsal.has_value();
      loops += static_cast<int>(decision->loops.size());
      promotions += static_cast<int>(decision->promoted.size());
      joined += static_cast<int>(std::count_if(decision->landmark_of.begin(), decision->landmark_of.end(),
                                               [](const auto& a) { return a.first != a.second; }));
    }
  }
  // Every kind of record was exercised by the real run.
  EXPECT_GT(loops, 0);
  EXPECT_GT(promotions, 0);
  EXPECT_GT(joined, 0);
  EXPECT_EQ(rehearsals, static_cast<int>(kSentTwice)) << "a frame sent again a second later is rehearsed";

  std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(path));
  ASSERT_NE(store, nullptr);
  PlaceDatabase rebuilt(PlaceDatabaseOptions{});
  Result<RebuildReport> report = RebuildIndex(*store, rebuilt);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_EQ(report->scenes, static_cast<std::int64_t>(held_out));
  EXPECT_EQ(report->loops, loops);
  EXPECT_EQ(report->rehearsals, rehearsals);

  ExpectSameStats(live.stats(), rebuilt.stats());
  // The rebuilt scenes' descriptors lie in the mapped descriptor file, which
  // the queries below then read at random (no read-around on a fault).
  const std::string descriptor_file = std::filesystem::canonical(storage::DescriptorFilePath(path)).string();
  int mappings = 0;
  for (const testing::ProcessMapping& m : testing::ProcessMappings()) {
    if (m.path != descriptor_file) continue;
    ++mappings;
    EXPECT_THAT(m.flags, ::testing::IsSupersetOf({"rd", "rr"}));
  }
  EXPECT_EQ(mappings, 1) << descriptor_file;
  for (std::size_t i = 0; i < kSentTwice; ++i) {
    const SequenceFrame& frame = (*frames)[i];
    EXPECT_EQ(rebuilt.FindScene(frame.robot, frame.time + 1.0), live.FindScene(frame.robot, frame.time + 1.0));
    EXPECT_EQ(rebuilt.FindScene(frame.robot, frame.time + 1.0), rebuilt.FindScene(frame.robot, frame.time));
    ASSERT_TRUE(rebuilt.FindScene(frame.robot, frame.time).has_value());
    EXPECT_EQ(rebuilt.GetScene(*rebuilt.FindScene(frame.robot, frame.time))->weight, 2);
  }
  for (std::size_t i = 0; i < held_out; ++i) {
    const std::optional<SceneId> id = live.FindScene((*frames)[i].robot, (*frames)[i].time);
    ASSERT_TRUE(id.has_value()) << "frame " << i;
    const std::optional<StoredScene> expected = live.GetScene(*id);
    const std::optional<StoredScene> actual = rebuilt.GetScene(*id);
    ASSERT_TRUE(expected && actual) << "scene " << id->value;
    testing::ExpectSameScene(*expected, *actual);
  }
  for (std::size_t i : {std::size_t{0}, std::size_t{7}, std::size_t{15}, held_out}) {
    SCOPED_TRACE("query with frame " + std::to_string(i));
    ExpectSameLoops(live.Query(described[i], 5), rebuilt.Query(described[i], 5));
  }
  // The next frame is decided alike by both.
  const SequenceFrame& next = (*frames)[held_out];
  Result<Decision> a = live.Decide(described[held_out], next.robot, next.time);
  Result<Decision> b = rebuilt.Decide(described[held_out], next.robot, next.time);
  ASSERT_TRUE(a.ok() && b.ok());
  testing::ExpectSameDecision(*a, *b);
  EXPECT_EQ(a->stats.index_objects, b->stats.index_objects);
  EXPECT_EQ(a->stats.landmark_matches, b->stats.landmark_matches);
  EXPECT_EQ(a->stats.candidates, b->stats.candidates);
}

TEST(RebuildTest, RebuildingIntoADatabaseThatHoldsScenesIsRefused) {
  testing::TempDir temp;
  std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(temp.File("placerec.db")));
  ASSERT_NE(store, nullptr);
  std::mt19937 rng(1);
  PlaceDatabase db(PlaceDatabaseOptions{});
  db.Restore(testing::FoundingDecision(testing::RandomScene(SceneId{1}, "r1", 0.0, 2, 10, rng)));
  EXPECT_EQ(RebuildIndex(*store, db).status().code(), StatusCode::kFailedPrecondition);
}

TEST(RebuildTest, AVisitorErrorStopsTheReadAndIsReturned) {
  testing::TempDir temp;
  std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(temp.File("placerec.db")));
  ASSERT_NE(store, nullptr);
  std::mt19937 rng(2);
  for (int id = 1; id <= 3; ++id) {
    ASSERT_TRUE(store->WriteFrame(FrameRecord{testing::PlainDecision(testing::RandomScene(SceneId{id}, "r1", id, 2, 10, rng)),
                                              1.0, {}})
                    .ok());
  }
  int visited = 0;
  const Status s = store->ForEachDecision([&](Decision&&) {
    ++visited;
    return visited == 2 ? Status(StatusCode::kCancelled, "enough") : Status::Ok();
  });
  EXPECT_EQ(s.code(), StatusCode::kCancelled);
  EXPECT_EQ(visited, 2);
  EXPECT_EQ(testing::ReadAll(*store).size(), 3u);  // the connection is fine afterwards
}

}  // namespace
}  // namespace placerec
