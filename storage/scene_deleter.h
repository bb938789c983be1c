// The SQL that deletes scenes (retention, an operator's forget; store.h
// DeleteScenes), one scene after another inside the writer's transaction:
// the loops either end of which is the scene (and their pairs), the frames
// rehearsed into it, the landmark assignments of its objects, its objects,
// their features (their descriptor extents freed for reuse: descriptor_space.h),
// its thumbnail and row, and its robot's row once the robot has nothing left.
// What the scene's decision assigned to other scenes' objects (a promotion
// of an earlier object) is kept, moved to the decision of the object's own
// scene, so that a rebuild still makes it an index object of its landmark.
//
//   Result<SceneDeleter> deleter = SceneDeleter::Prepare(connection);
//   Result<ScenesDeleted> deleted = deleter->Delete(ids, space);   // in the writer's transaction
//
// Thread-compatible: used by the writer thread only.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <unordered_set>

#include "storage/descriptor_space.h"
#include "storage/sqlite_handle.h"
#include "storage/store.h"

namespace placerec::storage {

// The scenes deleted lately, at most `capacity` of them: a frame decided
// before a deletion and written after it may still name them (the frames
// in the writer's queue and in the workers: a few hundred at most).
class RecentlyDeleted {
 public:
  explicit RecentlyDeleted(std::size_t capacity = 65536) : capacity_(capacity) {}
  void Add(SceneId id);
  bool Contains(SceneId id) const { return ids_.count(id) != 0; }

 private:
  std::size_t capacity_;
  std::deque<SceneId> order_;  // oldest first
  std::unordered_set<SceneId, SceneIdHash> ids_;
};

class SceneDeleter {
 public:
  static Result<SceneDeleter> Prepare(const Connection& connection);
  SceneDeleter(SceneDeleter&&) noexcept;
  SceneDeleter& operator=(SceneDeleter&&) noexcept;
  ~SceneDeleter();

  // Deletes the stored ones of `ids`; the others are not counted.
  Result<ScenesDeleted> Delete(std::span<const SceneId> ids, DescriptorSpace& space);

 private:
  struct Statements;
  explicit SceneDeleter(std::unique_ptr<Statements> statements);
  Status DeleteLoops(SceneId scene, ScenesDeleted& deleted);
  Status FreeDescriptors(SceneId scene, DescriptorSpace& space, ScenesDeleted& deleted);
  Status KeepPromotions(SceneId scene);
  Result<bool> DeleteOne(SceneId scene, DescriptorSpace& space, ScenesDeleted& deleted);

  std::unique_ptr<Statements> statements_;
};

}  // namespace placerec::storage
