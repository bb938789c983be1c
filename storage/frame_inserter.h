// The SQL that writes one frame: robot, scene, thumbnail, objects and their
// features (descriptors appended to the descriptor file, their offsets in
// the rows), promotions, landmark assignments, loops and their pairs (for a
// rehearsed frame instead: the scene it strengthens and a rehearsals row), with
// the checks only the database can make (duplicate scene id: ALREADY_EXISTS;
// a promoted object, landmark or loop scene that is not stored, or that
// disagrees with what is stored: INVALID_ARGUMENT). What it says of a scene
// deleted since it was decided (RecentlyDeleted) is dropped: a loop onto
// it, a promotion or an assignment of its objects; a landmark whose founder
// was deleted is still one while an object of it is stored (or, when none
// is, this frame's object founds it again, as PlaceDatabase::Apply does). A
// frame rehearsed into a scene deleted since is ABORTED: decided again, it
// is stored or rehearsed elsewhere.
//
//   Result<FrameInserter> inserter = FrameInserter::Prepare(connection);
//   Result<Savepoint> frame = Savepoint::Begin(connection);
//   Result<std::vector<LoopRecord>> loops = inserter->Insert(record, landmarks, descriptor_file);
//
// Thread-compatible: used by the writer thread only, inside its
// transaction; a failed Insert leaves partial rows for the savepoint to
// undo and appended descriptors for the writer to rewind.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "storage/descriptor_file.h"
#include "storage/descriptor_space.h"
#include "storage/frame_validation.h"
#include "storage/scene_deleter.h"
#include "storage/sqlite_handle.h"
#include "storage/store.h"

namespace placerec::storage {

class FrameInserter {
 public:
  // Prepares every statement once on the writer's connection.
  static Result<FrameInserter> Prepare(const Connection& connection);
  FrameInserter(FrameInserter&&) noexcept;
  FrameInserter& operator=(FrameInserter&&) noexcept;
  ~FrameInserter();

  // The frame's rows, its descriptors written to `descriptors` where
  // `space` places them (the rows hold their offsets); its loops with their
  // new ids (those onto scenes in `deleted` left out).
  Result<std::vector<LoopRecord>> Insert(const FrameRecord& frame, const FrameLandmarks& landmarks,
                                         DescriptorFile& descriptors, DescriptorSpace& space,
                                         const RecentlyDeleted& deleted);

  // Records the descriptor file's new committed end, in the transaction that commits it.
  Status SetDescriptorEnd(std::int64_t end);

 private:
  struct Statements;
  explicit FrameInserter(std::unique_ptr<Statements> statements);

  Result<std::int64_t> RobotRow(const RobotId& robot);
  Status InsertScene(const FrameRecord& frame, std::int64_t robot_row);
  Status InsertObjects(const Decision& decision, const FrameLandmarks& landmarks, DescriptorFile& descriptors,
                       DescriptorSpace& space);
  Status Promote(const Decision& decision, const FrameLandmarks& landmarks, const RecentlyDeleted& deleted);
  Status CheckLandmark(const Decision& decision, const ObjectKey& object, const LandmarkId& landmark,
                       const RecentlyDeleted& deleted);
  Status InsertAssignments(const Decision& decision, const RecentlyDeleted& deleted);
  Result<double> Rehearse(const FrameRecord& frame, std::int64_t robot_row, const RecentlyDeleted& deleted);
  Status CheckLoopScene(const StoredScene& scene, const Loop& loop);
  Result<LoopRecord> InsertLoop(const FrameRecord& frame, const Loop& loop, SceneId query, double query_capture_time);

  std::unique_ptr<Statements> statements_;
  std::vector<std::uint8_t> scratch_;       // a non-continuous descriptor matrix is copied here
};

}  // namespace placerec::storage
