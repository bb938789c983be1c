// placerec-store-crash-child FIXTURE TARGET FIRST_ID THREADS [DELETE_LAG]
//
// The process that crash_test.cc kills. It reads the scenes of FIXTURE (a
// placerec database holding pipeline output of the shared photos), opens
// TARGET and writes frames into it as fast as it can from THREADS threads,
// scene ids from FIRST_ID up, printing "ack ID" on its own line of stdout
// (flushed) once WriteFrame has returned (the store's log shares stdout). Scene i is fixture
// scene i mod N with id i. Each thread's frame after its first promotes an
// object of its previous frame, joins its landmark and closes a loop to it,
// so every kind of row is being written when the kill comes. With
// DELETE_LAG, each thread also deletes (Store::DeleteScenes) its own frame
// written DELETE_LAG frames before, after each frame, printing "deleting
// ID" before and "del ID" once the deletion has committed: kills land
// inside deletions too.
#include <sys/prctl.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "storage/store.h"

namespace placerec {
namespace {

// The decision a thread writes for scene `id`, given its previous frame.
Decision CrashFrame(const StoredScene& fixture, SceneId id, const RobotId& robot,
                    const std::optional<StoredScene>& previous) {
  Decision d;
  d.scene = fixture;
  d.scene.id = id;
  d.scene.robot = robot;
  d.scene.capture_time = static_cast<double>(id.value);
  d.scene.last_seen = d.scene.capture_time;
  const int n = static_cast<int>(d.scene.objects.size());
  d.index_object.assign(static_cast<std::size_t>(n), false);
  const bool linked = previous && n >= 2 && previous->objects.size() >= 3;
  if (linked) {
    const LandmarkId founder{previous->id, 0};
    d.promoted = {ObjectKey{previous->id, 2}};
    d.landmark_of.emplace_back(ObjectKey{previous->id, 2}, founder);
    d.loops.push_back(Loop{previous->id, previous->robot, previous->capture_time, 0.5, {{0, 0, 10}, {1, 2, 4}}, 30});
  }
  for (int i = 0; i < std::min(n, 2); ++i) {
    d.index_object[static_cast<std::size_t>(i)] = true;
    const ObjectKey key{id, i};
    d.landmark_of.emplace_back(key, i == 1 && linked ? LandmarkId{previous->id, 0} : key);
  }
  return d;
}

int Run(const std::string& fixture_path, const std::string& target_path, std::int64_t first_id, int threads,
        int delete_lag) {
  std::vector<StoredScene> fixture;
  {
    SqliteStoreOptions options;
    options.path = fixture_path;
    Result<std::unique_ptr<Store>> store = OpenSqliteStore(options);
    if (!store.ok()) {
      std::fprintf(stderr, "crash child: fixture: %s\n", store.status().ToString().c_str());
      return 2;
    }
    const Status read = (*store)->ForEachDecision([&](Decision&& d) {
      fixture.push_back(std::move(d.scene));
      return Status::Ok();
    });
    if (!read.ok() || fixture.empty()) {
      std::fprintf(stderr, "crash child: fixture unreadable or empty: %s\n", read.ToString().c_str());
      return 2;
    }
  }
  SqliteStoreOptions options;
  options.path = target_path;
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  if (!store.ok()) {
    std::fprintf(stderr, "crash child: target: %s\n", store.status().ToString().c_str());
    return 2;
  }
  std::atomic<std::int64_t> next_id{first_id};
  std::mutex out;
  std::vector<std::thread> writers;
  for (int t = 0; t < threads; ++t) {
    writers.emplace_back([&, t] {
      RobotId robot{"crash-"};
      robot.value += std::to_string(t);
      std::optional<StoredScene> previous;
      std::deque<SceneId> written_ids;
      for (;;) {
        const SceneId id{next_id.fetch_add(1)};
        Decision d = CrashFrame(fixture[static_cast<std::size_t>(id.value) % fixture.size()], id, robot, previous);
        StoredScene scene = d.scene;
        Result<FrameWritten> written = (*store)->WriteFrame(FrameRecord{std::move(d), 1.0, {}});
        if (!written.ok()) {
          std::fprintf(stderr, "crash child: scene %lld: %s\n", static_cast<long long>(id.value),
                       written.status().ToString().c_str());
          std::_Exit(3);
        }
        {
          std::lock_guard lock(out);
          std::printf("ack %lld\n", static_cast<long long>(id.value));
          std::fflush(stdout);
        }
        previous = std::move(scene);
        written_ids.push_back(id);
        if (delete_lag <= 0 || static_cast<int>(written_ids.size()) <= delete_lag) continue;
        const SceneId old = written_ids.front();
        written_ids.pop_front();
        {
          std::lock_guard lock(out);
          std::printf("deleting %lld\n", static_cast<long long>(old.value));
          std::fflush(stdout);
        }
        Result<ScenesDeleted> deleted = (*store)->DeleteScenes({old});
        if (!deleted.ok() || deleted->scenes.size() != 1) {
          std::fprintf(stderr, "crash child: deleting scene %lld failed\n", static_cast<long long>(old.value));
          std::_Exit(3);
        }
        std::lock_guard lock(out);
        std::printf("del %lld\n", static_cast<long long>(old.value));
        std::fflush(stdout);
      }
    });
  }
  for (std::thread& w : writers) w.join();
  return 0;
}

}  // namespace
}  // namespace placerec

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) {
    std::fprintf(stderr, "usage: %s FIXTURE TARGET FIRST_ID THREADS [DELETE_LAG]\n", argv[0]);
    return 2;
  }
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the test that runs it
  return placerec::Run(argv[1], argv[2], std::atoll(argv[3]), std::atoi(argv[4]), argc == 6 ? std::atoi(argv[5]) : 0);
}
