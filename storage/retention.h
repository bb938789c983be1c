// Retention and forgetting across the in-memory index and its durable
// mirror (issue: a service that runs for months). Scenes leave the index
// first (PlaceDatabase::Remove), then storage in one transaction
// (Store::DeleteScenes): once a scene is out of the index no new decision
// names it, and a frame decided before drops what it said of it at its
// write. If the storage transaction fails the scenes stay stored; they come
// back at the next start and are evicted again (retention), or the operator
// forgets again (a selection is read from storage, so the retry finds them).
//
//   SceneRetention retention(database, store);
//   retention.Enforce();                                    // after each applied frame
//   Result<ScenesDeleted> gone = retention.Forget(SceneSelection{.robot = RobotId{"r7"}});
//
// Thread-safe: evictions and forgets run one at a time; a frame that finds
// an eviction under way leaves the limit to it.
#pragma once

#include <cstdint>
#include <mutex>

#include "core/places/place_database.h"
#include "storage/store.h"

namespace placerec {

class SceneRetention {
 public:
  SceneRetention(PlaceDatabase& database, Store& store) : database_(database), store_(store) {}

  // Evicts what PlaceDatabase::SelectEvictions names (RetentionOptions); an
  // empty answer when within the limits, retention is off, or another
  // thread is evicting.
  Result<ScenesDeleted> Enforce();

  // Forgets every stored scene the selection names. INVALID_ARGUMENT for a
  // selection that names everything (no robot, no time bound), an empty
  // robot name, or a time range that is empty or not a number.
  Result<ScenesDeleted> Forget(const SceneSelection& selection);

  struct Counts {
    std::int64_t evicted_scenes = 0;    // by retention since start
    std::int64_t evictions = 0;         // eviction transactions since start
    std::int64_t forgotten_scenes = 0;  // by operators since start
    std::int64_t deleted_loops = 0;     // loops that went with either
  };
  Counts counts() const;

 private:
  Result<ScenesDeleted> RemoveAndDelete(std::vector<SceneId> ids);

  PlaceDatabase& database_;
  Store& store_;
  std::mutex running_;         // one eviction or forget at a time
  mutable std::mutex counts_mutex_;
  Counts counts_;              // guarded by counts_mutex_
};

}  // namespace placerec
