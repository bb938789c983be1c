// A full disk, made honest with RLIMIT_FSIZE in a forked child (SIGXFSZ
// ignored, so write() fails with EFBIG as it would on a full device; SQLite
// reports SQLITE_IOERR_WRITE, the store RESOURCE_EXHAUSTED): the frame that
// does not fit is refused with a clear error and not stored, nothing stored
// before is lost, and the same frame is written once the limit is raised
// in the same process.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "storage/store.h"
#include "tests/storage/store_test_support.h"

namespace placerec {
namespace {

constexpr int kStoredFirst = 5;
constexpr int kMostAttempts = 40;

Decision FullDiskFrame(int id, std::mt19937& rng) {
  return testing::FoundingDecision(testing::RandomScene(SceneId{id}, "r1", id * 1.0, 8, 60, rng));
}

std::set<std::int64_t> StoredIds(Store& store, Status& status) {
  std::set<std::int64_t> ids;
  status = store.ForEachDecision([&](Decision&& d) {
    ids.insert(d.scene.id.value);
    return Status::Ok();
  });
  return ids;
}

std::int64_t FileSize(const std::string& path) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  return error ? 0 : static_cast<std::int64_t>(size);
}

// Runs in the forked child: 0 when everything held, else a code and a message on stderr.
int FullDiskScenario(const std::string& path) {
  const auto fail = [](int code, const std::string& what) {
    std::fprintf(stderr, "full disk scenario: %s\n", what.c_str());
    return code;
  };
  signal(SIGXFSZ, SIG_IGN);
  SqliteStoreOptions options = testing::OptionsAt(path);
  options.wal_truncate_bytes = std::int64_t{1} << 40;  // no checkpoint(TRUNCATE) in the way
  Result<std::unique_ptr<Store>> opened = OpenSqliteStore(options);
  if (!opened.ok()) return fail(10, opened.status().ToString());
  Store& store = **opened;
  std::mt19937 rng(17);
  std::set<std::int64_t> acknowledged;
  for (int id = 1; id <= kStoredFirst; ++id) {
    if (!store.WriteFrame(FrameRecord{FullDiskFrame(id, rng), 1.0, {}}).ok()) return fail(11, "first frames");
    acknowledged.insert(id);
  }
  rlimit limit{};
  getrlimit(RLIMIT_FSIZE, &limit);
  const rlim_t hard = limit.rlim_max;
  limit.rlim_cur = static_cast<rlim_t>(
      std::max({FileSize(path), FileSize(path + "-wal"), FileSize(path + "-descriptors")}) + (256 << 10));
  if (setrlimit(RLIMIT_FSIZE, &limit) != 0) return fail(12, "setrlimit");

  int refused_id = 0;
  Status refusal;
  Decision refused;
  for (int id = kStoredFirst + 1; id <= kStoredFirst + kMostAttempts && refused_id == 0; ++id) {
    Decision d = FullDiskFrame(id, rng);
    Result<FrameWritten> r = store.WriteFrame(FrameRecord{d, 1.0, {}});
    if (r.ok()) {
      acknowledged.insert(id);
    } else {
      refused_id = id;
      refusal = r.status();
      refused = std::move(d);
    }
  }
  if (refused_id == 0) return fail(13, "no write failed under the file size limit");
  std::fprintf(stderr, "full disk scenario: scene %d refused: %s\n", refused_id, refusal.ToString().c_str());
  if (refusal.code() != StatusCode::kResourceExhausted) return fail(14, "wrong code: " + refusal.ToString());
  if (refusal.message().find("file size limit") == std::string::npos) return fail(15, "unclear: " + refusal.message());

  Status read;
  if (StoredIds(store, read) != acknowledged || !read.ok()) return fail(16, "stored scenes differ: " + read.ToString());
  if (store.GetScene(SceneId{refused_id}).status().code() != StatusCode::kNotFound) {
    return fail(17, "the refused frame is stored");
  }

  limit.rlim_cur = hard;
  if (setrlimit(RLIMIT_FSIZE, &limit) != 0) return fail(18, "raising the limit");
  Result<FrameWritten> retried = store.WriteFrame(FrameRecord{std::move(refused), 1.0, {}});  // the same frame
  if (!retried.ok()) return fail(19, "after raising the limit: " + retried.status().ToString());
  acknowledged.insert(refused_id);
  if (StoredIds(store, read) != acknowledged || !read.ok()) return fail(20, "after the retry: " + read.ToString());
  return 0;
}

TEST(FullDiskTest, AFrameThatDoesNotFitIsRefusedNothingIsLostAndWritingResumes) {
  testing::TempDir dir;
  const std::string path = dir.File("placerec.db");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) _exit(FullDiskScenario(path));
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the scenario died, status " << status;
  ASSERT_EQ(WEXITSTATUS(status), 0) << "the scenario failed: see its message above";

  // The file the child left: sound, with every frame it acknowledged.
  SqliteStoreOptions options = testing::OptionsAt(path);
  options.full_integrity_check = true;
  std::unique_ptr<Store> store = testing::OpenStore(options);
  ASSERT_NE(store, nullptr);
  Status read;
  const std::set<std::int64_t> ids = StoredIds(*store, read);
  ASSERT_TRUE(read.ok()) << read.ToString();
  EXPECT_GT(ids.size(), static_cast<std::size_t>(kStoredFirst));
  EXPECT_EQ(*ids.begin(), 1);
  EXPECT_EQ(static_cast<std::size_t>(*ids.rbegin()), ids.size());  // 1..n, none missing
}

}  // namespace
}  // namespace placerec
