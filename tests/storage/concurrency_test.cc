// Concurrency: several threads writing at once share commits (group
// commit) and every acknowledged frame is stored; reads run while frames
// are being written, and while the writer is held up by a lock.
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "storage/store.h"
#include "tests/storage/store_test_support.h"

namespace placerec {
namespace {

constexpr int kWriters = 8;
constexpr int kFramesPerWriter = 25;

TEST(ConcurrencyTest, ConcurrentWritersShareCommitsAndEveryAcknowledgedFrameIsStored) {
  testing::TempDir dir;
  std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(dir.File("placerec.db")));
  ASSERT_NE(store, nullptr);
  // Frames made up front, one robot per writer; ids interleave across writers.
  std::vector<std::vector<FrameRecord>> frames(kWriters);
  std::mt19937 rng(99);
  for (int w = 0; w < kWriters; ++w) {
    for (int k = 0; k < kFramesPerWriter; ++k) {
      const int id = k * kWriters + w + 1;
      std::string robot = "w";
      robot += std::to_string(w);
      frames[static_cast<std::size_t>(w)].push_back(
          FrameRecord{testing::FoundingDecision(testing::RandomScene(SceneId{id}, robot, k * 1.0, 5, 20, rng)), 1.0, {}});
    }
  }
  std::atomic<int> largest_group{0};
  std::atomic<bool> writing{true};
  std::vector<std::set<std::int64_t>> acknowledged(kWriters);
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    writers.emplace_back([&, w] {
      for (const FrameRecord& f : frames[static_cast<std::size_t>(w)]) {
        Result<FrameWritten> r = store->WriteFrame(f);
        EXPECT_TRUE(r.ok()) << r.status().ToString();
        if (!r.ok()) continue;
        acknowledged[static_cast<std::size_t>(w)].insert(f.decision.scene.id.value);
        int seen = largest_group.load();
        while (r->frames_in_transaction > seen && !largest_group.compare_exchange_weak(seen, r->frames_in_transaction)) {
        }
      }
    });
  }
  // Meanwhile: counts only grow, and every listed scene can be read whole.
  int reads = 0;
  std::int64_t last_scenes = 0;
  std::thread reader([&] {
    while (writing.load()) {
      Result<StoreCounts> counts = store->Counts();
      ASSERT_TRUE(counts.ok()) << counts.status().ToString();
      EXPECT_GE(counts->scenes, last_scenes);
      EXPECT_EQ(counts->objects, 5 * counts->scenes);
      last_scenes = counts->scenes;
      Result<std::vector<SceneSummary>> listed = store->ListScenes(RobotId{"w3"}, SceneId{0}, 100);
      ASSERT_TRUE(listed.ok()) << listed.status().ToString();
      for (const SceneSummary& s : *listed) {
        Result<SceneDetails> details = store->GetScene(s.id);
        ASSERT_TRUE(details.ok()) << details.status().ToString();
        EXPECT_EQ(details->objects.size(), 5u);
        EXPECT_EQ(details->summary.index_object_count, 5);
      }
      ++reads;
    }
  });
  for (std::thread& t : writers) t.join();
  writing = false;
  reader.join();

  EXPECT_GT(largest_group.load(), 1) << "no two frames ever shared a commit";
  EXPECT_GT(reads, 0);
  std::set<std::int64_t> all;
  for (const std::set<std::int64_t>& ids : acknowledged) all.insert(ids.begin(), ids.end());
  EXPECT_EQ(all.size(), static_cast<std::size_t>(kWriters * kFramesPerWriter));
  std::set<std::int64_t> stored;
  for (const Decision& d : testing::ReadAll(*store)) stored.insert(d.scene.id.value);
  EXPECT_EQ(stored, all);
  RecordProperty("largest_group", std::to_string(largest_group.load()));
}

TEST(ConcurrencyTest, ReadsDoNotWaitForABlockedWriter) {
  testing::TempDir dir;
  const std::string path = dir.File("placerec.db");
  SqliteStoreOptions options = testing::OptionsAt(path);
  options.busy_timeout_ms = 60000;
  std::unique_ptr<Store> store = testing::OpenStore(options);
  ASSERT_NE(store, nullptr);
  std::mt19937 rng(5);
  ASSERT_TRUE(store->WriteFrame(FrameRecord{testing::PlainDecision(testing::RandomScene(SceneId{1}, "r1", 0.0, 3, 10, rng)),
                                            1.0, {}})
                  .ok());
  // Another connection holds the write lock: the store's writer waits in BEGIN IMMEDIATE with frame 2.
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  const FrameRecord second{testing::PlainDecision(testing::RandomScene(SceneId{2}, "r1", 1.0, 3, 10, rng)), 1.0, {}};
  std::future<Result<FrameWritten>> blocked = std::async(std::launch::async, [&] { return store->WriteFrame(second); });

  // The reads answer (from the last commit) while the write cannot; the
  // bound only turns a hang into a failure.
  std::future<bool> reads = std::async(std::launch::async, [&] {
    Result<StoreCounts> counts = store->Counts();
    Result<SceneDetails> scene = store->GetScene(SceneId{1});
    const std::vector<Decision> all = testing::ReadAll(*store);
    return counts.ok() && counts->scenes == 1 && scene.ok() && all.size() == 1;
  });
  const bool answered = reads.wait_for(std::chrono::seconds(30)) == std::future_status::ready;
  EXPECT_EQ(blocked.wait_for(std::chrono::seconds(0)), std::future_status::timeout) << "the write did not wait";
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  ASSERT_TRUE(answered) << "reads waited behind the blocked writer";
  EXPECT_TRUE(reads.get());
  EXPECT_TRUE(blocked.get().ok());
  EXPECT_EQ(testing::ReadAll(*store).size(), 2u);
}

}  // namespace
}  // namespace placerec
