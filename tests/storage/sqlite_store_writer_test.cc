// The SQLite store's writer on real files: a failing frame inside a group
// commit fails alone, the writer queue bound, a database locked by another
// process, Flush, the WAL kept bounded, and the options' checks.
#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <future>
#include <map>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "storage/descriptor_file.h"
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

// Another process's write transaction on the same file, held until Release.
class ExternalWriteLock {
 public:
  explicit ExternalWriteLock(const std::string& path) {
    EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db_);
  }
  ~ExternalWriteLock() {
    Release();
    sqlite3_close(db_);
  }
  void Release() {
    if (held_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    held_ = false;
  }

 private:
  sqlite3* db_ = nullptr;
  bool held_ = true;
};

class SqliteStoreWriterTest : public ::testing::Test {
 protected:
  std::string path() const { return dir_.File("placerec.db"); }

  TempDir dir_;
  std::mt19937 rng_{7};
};

TEST_F(SqliteStoreWriterTest, AFailingFrameInAGroupFailsAlone) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->WriteFrame(FrameRecord{PlainDecision(RandomScene(SceneId{1}, "r1", 0.0, 2, 8, rng_)), 1.0, {}}).ok());
  // The writer is held in BEGIN IMMEDIATE by another connection while the
  // blocker's frame is in its hands, so the next three queue up and are taken together.
  ExternalWriteLock lock(path());
  std::vector<FrameRecord> frames;
  for (int id : {2, 3, 1, 4}) {  // 1 is a duplicate
    frames.push_back(FrameRecord{PlainDecision(RandomScene(SceneId{id}, "r1", id * 1.0, 2, 8, rng_)), 1.0, {}});
  }
  std::vector<Result<FrameWritten>> results(frames.size(), Status(StatusCode::kUnknown, "not run"));
  std::vector<std::thread> writers;
  writers.emplace_back([&] { results[0] = store->WriteFrame(frames[0]); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the writer takes the blocker alone
  for (std::size_t i = 1; i < frames.size(); ++i) {
    writers.emplace_back([&, i] { results[i] = store->WriteFrame(frames[i]); });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // the other three are queued
  lock.Release();
  for (std::thread& t : writers) t.join();
  ASSERT_TRUE(results[0].ok()) << results[0].status().ToString();
  EXPECT_EQ(results[2].status().code(), StatusCode::kAlreadyExists) << results[2].status().ToString();
  ASSERT_TRUE(results[1].ok()) << results[1].status().ToString();
  ASSERT_TRUE(results[3].ok()) << results[3].status().ToString();
  // Both shared the duplicate's transaction, which committed without it
  // (2, or 3 when the blocker was slow enough to join them).
  EXPECT_EQ(results[1]->frames_in_transaction, results[3]->frames_in_transaction);
  EXPECT_GE(results[1]->frames_in_transaction, 2);
  std::vector<std::int64_t> stored;
  for (const Decision& d : ReadAll(*store)) stored.push_back(d.scene.id.value);
  EXPECT_EQ(stored, (std::vector<std::int64_t>{1, 2, 3, 4}));
}

TEST_F(SqliteStoreWriterTest, AFullQueueAnswersResourceExhausted) {
  SqliteStoreOptions options = OptionsAt(path());
  options.max_frames_per_transaction = 1;
  options.max_queued_frames = 2;
  options.busy_timeout_ms = 120000;  // the writer waits for the lock instead of failing
  std::unique_ptr<Store> store = OpenStore(options);
  ASSERT_NE(store, nullptr);
  ExternalWriteLock lock(path());
  // While the writer is blocked it holds one frame and the queue two:
  // of five frames at least two are refused at once.
  constexpr int kFrames = 5;
  std::vector<FrameRecord> frames;
  for (int i = 0; i < kFrames; ++i) {
    std::string robot = "r";
    robot += std::to_string(i);
    frames.push_back(FrameRecord{PlainDecision(RandomScene(SceneId{i + 1}, robot, 0.0, 1, 8, rng_)), 1.0, {}});
  }
  std::vector<Result<FrameWritten>> results(kFrames, Status(StatusCode::kUnknown, "not run"));
  std::atomic<int> refused{0};
  std::vector<std::thread> writers;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    writers.emplace_back([&, i] {
      results[i] = store->WriteFrame(frames[i]);
      if (results[i].status().code() == StatusCode::kResourceExhausted) ++refused;
    });
  }
  for (int wait = 0; refused.load() < kFrames - 3 && wait < 600; ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  lock.Release();
  for (std::thread& t : writers) t.join();
  std::set<std::int64_t> acknowledged;
  for (int i = 0; i < kFrames; ++i) {
    const Result<FrameWritten>& r = results[static_cast<std::size_t>(i)];
    if (r.ok()) {
      acknowledged.insert(i + 1);
      continue;
    }
    EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted) << r.status().ToString();
    EXPECT_NE(r.status().message().find("queue is full"), std::string::npos);
  }
  EXPECT_GE(refused.load(), kFrames - 3);  // three when all five came before the writer took one
  std::set<std::int64_t> stored;
  for (const Decision& d : ReadAll(*store)) stored.insert(d.scene.id.value);
  EXPECT_EQ(stored, acknowledged);
}

TEST_F(SqliteStoreWriterTest, ALockedDatabaseTimesOutAsUnavailableAndWritingResumes) {
  SqliteStoreOptions options = OptionsAt(path());
  options.busy_timeout_ms = 100;
  std::unique_ptr<Store> store = OpenStore(options);
  ASSERT_NE(store, nullptr);
  {
    ExternalWriteLock lock(path());
    Result<FrameWritten> r =
        store->WriteFrame(FrameRecord{PlainDecision(RandomScene(SceneId{1}, "r1", 0.0, 1, 8, rng_)), 1.0, {}});
    EXPECT_EQ(r.status().code(), StatusCode::kUnavailable) << r.status().ToString();
    EXPECT_NE(r.status().message().find("locked"), std::string::npos) << r.status().message();
  }
  EXPECT_TRUE(store->WriteFrame(FrameRecord{PlainDecision(RandomScene(SceneId{1}, "r1", 0.0, 1, 8, rng_)), 1.0, {}}).ok());
  EXPECT_EQ(ReadAll(*store).size(), 1u);
}

TEST_F(SqliteStoreWriterTest, FlushWaitsForTheQueuedFramesAndWritingGoesOn) {
  std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
  ASSERT_NE(store, nullptr);
  EXPECT_TRUE(store->Flush().ok());  // nothing queued: returns at once
  const FrameRecord first{PlainDecision(RandomScene(SceneId{1}, "r1", 0.0, 2, 8, rng_)), 1.0, {}};
  const FrameRecord second{PlainDecision(RandomScene(SceneId{2}, "r1", 1.0, 2, 8, rng_)), 1.0, {}};
  auto lock = std::make_unique<ExternalWriteLock>(path());
  std::future<Result<FrameWritten>> written = std::async(std::launch::async, [&] { return store->WriteFrame(first); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the frame is queued, its commit blocked
  std::future<Status> flushed = std::async(std::launch::async, [&] { return store->Flush(); });
  EXPECT_EQ(flushed.wait_for(std::chrono::milliseconds(300)), std::future_status::timeout)
      << "Flush returned before the queued frame was committed";
  lock.reset();
  EXPECT_TRUE(flushed.get().ok());
  EXPECT_EQ(store->GetScene(SceneId{1}).status().code(), StatusCode::kOk);  // committed once Flush returned
  EXPECT_TRUE(written.get().ok());
  EXPECT_TRUE(store->WriteFrame(second).ok());
  EXPECT_EQ(ReadAll(*store).size(), 2u);
}

TEST_F(SqliteStoreWriterTest, TheWalStaysBoundedUnderContinuousWrites) {
  SqliteStoreOptions options = OptionsAt(path());
  constexpr std::int64_t kTruncate = 1 << 20;
  options.wal_truncate_bytes = kTruncate;
  std::unique_ptr<Store> store = OpenStore(options);
  ASSERT_NE(store, nullptr);
  // A 64 KB thumbnail and 4 KB of keypoints a frame, 200 frames: 14 MB
  // through the WAL (more with page overhead), which autocheckpoint alone
  // (1000 pages, 32 MB) would let it grow to. The 56 KB of descriptors a
  // frame go to the descriptor file, not through the WAL.
  constexpr int kFrames = 200;
  constexpr std::size_t kThumbnailBytes = 64 << 10;
  std::int64_t largest_wal = 0;
  std::int64_t written_bytes = 0;
  std::int64_t descriptor_bytes = 0;
  for (int id = 1; id <= kFrames; ++id) {
    Decision d = FoundingDecision(RandomScene(SceneId{id}, "r1", id * 1.0, 10, 55, rng_));
    written_bytes += static_cast<std::int64_t>(kThumbnailBytes);
    for (const StoredObject& o : d.scene.objects) {
      written_bytes += static_cast<std::int64_t>(o.keypoints.size() * sizeof(cv::Point2f));
      descriptor_bytes += static_cast<std::int64_t>(o.descriptors.total());
    }
    ASSERT_TRUE(store->WriteFrame(FrameRecord{std::move(d), 1.0, FakeJpeg(kThumbnailBytes, 5)}).ok());
    Result<StoreCounts> counts = store->Counts();
    ASSERT_TRUE(counts.ok());
    largest_wal = std::max(largest_wal, counts->wal_bytes);
  }
  // The bound: the truncate threshold plus one frame's commit, seen before its checkpoint.
  EXPECT_LT(largest_wal, kTruncate + (2 << 20)) << "largest -wal " << largest_wal;
  EXPECT_GT(written_bytes, 4 * (kTruncate + (2 << 20)));
  RecordProperty("largest_wal_bytes", std::to_string(largest_wal));
  Result<StoreCounts> counts = store->Counts();
  ASSERT_TRUE(counts.ok());
  EXPECT_GT(counts->file_bytes, written_bytes);  // checkpointed into the main file
  EXPECT_EQ(counts->descriptor_file_bytes, storage::kDescriptorFileHeaderBytes + descriptor_bytes);
}

TEST(SqliteStoreOptionsTest, DefaultsAreValidAndBadValuesAreNot) {
  EXPECT_TRUE(SqliteStoreOptions{}.Validate().ok());
  const auto bad = [](auto change) {
    SqliteStoreOptions o;
    change(o);
    return o.Validate().code() == StatusCode::kInvalidArgument;
  };
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.path.clear(); }));
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.busy_timeout_ms = -1; }));
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.max_frames_per_transaction = 0; }));
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.max_queued_frames = 0; }));
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.read_connections = 0; }));
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.wal_autocheckpoint_pages = -1; }));
  EXPECT_TRUE(bad([](SqliteStoreOptions& o) { o.wal_truncate_bytes = -1; }));
  SqliteStoreOptions invalid;
  invalid.max_queued_frames = 0;
  EXPECT_EQ(OpenSqliteStore(invalid).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace placerec

