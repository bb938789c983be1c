// Crash consistency: placerec-store-crash-child writes frames of real
// pipeline output as fast as it can and is SIGKILLed at random moments,
// 50 times over one growing database. After each kill the database must
// open (its integrity_check ok), hold every acknowledged scene complete,
// hold no incomplete scene, and rebuild an index holding all of them. A
// second run has the child delete its frames a few frames behind (as
// retention does): then every acknowledged frame whose deletion was not
// acknowledged is still there, and no row points at a deleted scene.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "storage/store.h"
#include "tests/storage/store_test_support.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kKills = 50;
constexpr int kChildThreads = 3;

// A running child: its pid and the read end of its stdout.
struct Child {
  pid_t pid = -1;
  int stdout_fd = -1;
};

Child Spawn(const std::string& fixture, const std::string& target, std::int64_t first_id, int delete_lag) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const std::string first = std::to_string(first_id);
  const std::string threads = std::to_string(kChildThreads);
  const std::string lag = std::to_string(delete_lag);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    execl(PLACEREC_STORE_CRASH_CHILD, PLACEREC_STORE_CRASH_CHILD, fixture.c_str(), target.c_str(), first.c_str(),
          threads.c_str(), lag.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  return Child{pid, fds[0]};
}

// When the kill comes: `delay` after the spawn, or after the first acknowledged frame.
struct KillPlan {
  bool after_first_ack = true;
  std::chrono::milliseconds delay{0};
};

// What the child acknowledged: frames written, deletions asked and committed.
struct Acknowledged {
  std::vector<std::int64_t> written;
  std::vector<std::int64_t> deleting;
  std::vector<std::int64_t> deleted;
};

// Reads the child's output until the planned moment, kills it, then reads
// what it had written before it died.
Acknowledged RunUntilKilled(const Child& child, const KillPlan& plan, int& exit_status) {
  std::string text;
  char buffer[4096];
  bool open = true;
  // Start-up (exec, fixture, opening the target) is bounded generously; the delay runs from the first ack.
  Clock::time_point deadline = plan.after_first_ack ? Clock::now() + std::chrono::seconds(20) : Clock::now() + plan.delay;
  bool acked = false;
  while (open && Clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    pollfd p{child.stdout_fd, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(std::max<long>(left, 0))) <= 0) continue;
    const ssize_t n = read(child.stdout_fd, buffer, sizeof buffer);
    if (n <= 0) {
      open = false;
    } else {
      text.append(buffer, static_cast<std::size_t>(n));
    }
    if (plan.after_first_ack && !acked && text.find("ack ") != std::string::npos) {
      acked = true;
      deadline = Clock::now() + plan.delay;
    }
  }
  kill(child.pid, SIGKILL);
  waitpid(child.pid, &exit_status, 0);
  for (ssize_t n; (n = read(child.stdout_fd, buffer, sizeof buffer)) > 0;) {
    text.append(buffer, static_cast<std::size_t>(n));
  }
  close(child.stdout_fd);
  Acknowledged acks;
  std::size_t start = 0;
  // "ack ID", "deleting ID" and "del ID" lines; a torn last line has no newline and is not counted.
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
    const std::string line = text.substr(start, end - start);
    if (line.rfind("ack ", 0) == 0) acks.written.push_back(std::stoll(line.substr(4)));
    if (line.rfind("deleting ", 0) == 0) acks.deleting.push_back(std::stoll(line.substr(9)));
    if (line.rfind("del ", 0) == 0) acks.deleted.push_back(std::stoll(line.substr(4)));
  }
  return acks;
}

// PRAGMA foreign_key_check's rows: a row pointing at a deleted scene, loop or robot.
int ForeignKeyViolations(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA foreign_key_check", -1, &stmt, nullptr);
  int rows = 0;
  while (sqlite3_step(stmt) == SQLITE_ROW) ++rows;
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return rows;
}

// PRAGMA integrity_check's answer ("ok"); "ok" for a file not created yet.
// Opened for writing, as the next store opens it: a WAL that a kill left
// needs recovery, which a read-only connection cannot run (its check then
// fails to start, and SQLite's error is the answer).
std::string IntegrityCheck(const std::string& path) {
  if (!std::filesystem::exists(path)) return "ok";
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr);
  sqlite3_stmt* stmt = nullptr;
  std::string result;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr) == SQLITE_OK) {
    int rc = SQLITE_OK;
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) result += reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    if (rc != SQLITE_DONE) result += std::string("integrity_check failed: ") + sqlite3_errmsg(db);
  } else {
    result = std::string("integrity_check did not start: ") + sqlite3_errmsg(db);
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return result;
}

// The ids of every stored scene, through the operators' list of each writer's robot.
std::set<std::int64_t> StoredSceneIds(Store& store) {
  std::set<std::int64_t> ids;
  for (int t = 0; t < kChildThreads; ++t) {
    RobotId robot{"crash-"};
    robot.value += std::to_string(t);
    for (SceneId after{0};;) {
      Result<std::vector<SceneSummary>> page = store.ListScenes(robot, after, 1000);
      EXPECT_TRUE(page.ok()) << page.status().ToString();
      if (!page.ok() || page->empty()) break;
      for (const SceneSummary& s : *page) ids.insert(s.id.value);
      after = page->back().id;
    }
  }
  return ids;
}

// `kills` kills of the child, which deletes its frames `delete_lag` behind (0: never).
void KillRepeatedly(int kills, int delete_lag) {
  testing::TempDir dir;
  const std::string fixture_path = dir.File("fixture.db");
  const std::string target = dir.File("target.db");
  std::vector<StoredScene> fixture;
  {
    std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(fixture_path));
    ASSERT_NE(store, nullptr);
    const std::vector<SceneDescription> photos = testing::DescribePhotos("castle-P30", 4);
    ASSERT_EQ(photos.size(), 4u);
    for (std::size_t i = 0; i < photos.size(); ++i) {
      StoredScene scene = ToStoredScene(photos[i], RobotId{"fixture"}, 0.0);
      scene.id = SceneId{static_cast<std::int64_t>(i + 1)};
      ASSERT_GE(scene.objects.size(), 3u);
      // Five real objects a scene (~300 descriptors) keep the 50 checks of a growing file short.
      if (scene.objects.size() > 5) scene.objects.resize(5);
      fixture.push_back(scene);
      ASSERT_TRUE(store->WriteFrame(FrameRecord{testing::PlainDecision(std::move(scene)), 0.0, {}}).ok());
    }
  }
  // The scene the child writes for `id` (store_crash_child.cc), robot aside.
  const auto expected = [&](std::int64_t id) {
    StoredScene s = fixture[static_cast<std::size_t>(id) % fixture.size()];
    s.id = SceneId{id};
    s.capture_time = static_cast<double>(id);
    s.last_seen = s.capture_time;
    return s;
  };

  // One kill in five at any moment of the child's start-up (opening,
  // migrating, the first frames), the others while it is writing.
  std::mt19937 rng(20241215);
  std::uniform_int_distribution<int> startup_ms(0, 400);
  std::uniform_int_distribution<int> writing_ms(0, 100);
  std::set<std::int64_t> acknowledged;
  std::set<std::int64_t> deleting;  // asked: gone or not, as the kill fell
  std::set<std::int64_t> deleted;   // committed: gone
  std::int64_t next_id = 1;
  int kills_after_acks = 0;
  for (int kill = 0; kill < kills; ++kill) {
    SCOPED_TRACE("kill " + std::to_string(kill));
    const Child child = Spawn(fixture_path, target, next_id, delete_lag);
    ASSERT_GT(child.pid, 0);
    KillPlan plan;
    plan.after_first_ack = kill % 5 != 0;
    plan.delay = std::chrono::milliseconds(plan.after_first_ack ? writing_ms(rng) : startup_ms(rng));
    int status = 0;
    const Acknowledged acks = RunUntilKilled(child, plan, status);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the child ended by itself, status " << status;
    acknowledged.insert(acks.written.begin(), acks.written.end());
    deleting.insert(acks.deleting.begin(), acks.deleting.end());
    deleted.insert(acks.deleted.begin(), acks.deleted.end());
    if (!acks.written.empty()) ++kills_after_acks;

    ASSERT_EQ(IntegrityCheck(target), "ok");
    if (std::filesystem::exists(target)) {
      ASSERT_EQ(ForeignKeyViolations(target), 0);
    }
    std::unique_ptr<Store> store = testing::OpenStore(testing::OptionsAt(target));
    ASSERT_NE(store, nullptr);
    PlaceDatabase rebuilt(PlaceDatabaseOptions{});
    Result<RebuildReport> report = RebuildIndex(*store, rebuilt);
    ASSERT_TRUE(report.ok()) << report.status().ToString();
    // Every stored scene, acknowledged or not, is in the index and complete.
    const std::set<std::int64_t> stored = StoredSceneIds(*store);
    EXPECT_EQ(rebuilt.stats().scenes, stored.size());
    for (std::int64_t id : stored) {
      const std::optional<StoredScene> scene = rebuilt.GetScene(SceneId{id});
      ASSERT_TRUE(scene.has_value()) << "scene " << id << " is not in the rebuilt index";
      StoredScene written = expected(id);
      written.robot = scene->robot;
      testing::ExpectSameScene(written, *scene);
    }
    for (std::int64_t id : acknowledged) {
      if (deleted.count(id)) {
        ASSERT_FALSE(stored.count(id)) << "scene " << id << " was deleted, acknowledged, and is back";
      } else if (!deleting.count(id)) {
        ASSERT_TRUE(stored.count(id)) << "acknowledged scene " << id << " is lost";
      }
    }
    for (const std::int64_t id : stored) next_id = std::max(next_id, id + 1);
    if (!acknowledged.empty()) next_id = std::max(next_id, *acknowledged.rbegin() + 1);
    if (::testing::Test::HasFailure()) return;
  }
  // The kills landed while frames were being written, not only at start-up.
  EXPECT_GE(kills_after_acks, kills * 4 / 5);
  EXPECT_GT(acknowledged.size(), static_cast<std::size_t>(kills));
  if (delete_lag > 0) {
    EXPECT_GT(deleted.size(), static_cast<std::size_t>(kills));
  }
  ::testing::Test::RecordProperty("acknowledged_frames", std::to_string(acknowledged.size()));
  ::testing::Test::RecordProperty("acknowledged_deletions", std::to_string(deleted.size()));
}

TEST(CrashTest, EveryAcknowledgedFrameSurvivesSigkillComplete) {
  PLACEREC_REQUIRE_DATA();
  KillRepeatedly(kKills, 0);
}

// Retention's deletions (a frame deleted six frames after it was written)
// with the kills: an acknowledged deletion stays done, an acknowledged
// frame not deleted stays stored, the rebuild (landmarks whose founders
// went included) succeeds, and no row points at a deleted scene.
TEST(CrashTest, SigkillDuringDeletionsLosesNoAcknowledgedFrameAndLeavesNoDanglingRow) {
  PLACEREC_REQUIRE_DATA();
  KillRepeatedly(20, 6);
}

}  // namespace
}  // namespace placerec
