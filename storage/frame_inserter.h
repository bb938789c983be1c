// The SQL that writes one frame: robot, scene, thumbnail, objects and their
// features (descriptors appended to the descriptor file, their offsets in
// the rows), promotions, landmark assignments, loops and their pairs (for a
// rehearsed frame instead: the scene it strengthens and a rehearsals row), with
// the checks only the database can make (duplicate scene id: ALREADY_EXISTS;
// a promoted object, landmark or loop scene that is not stored, or that
// disagrees with what is stored: INVALID_ARGUMENT).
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
#include "storage/frame_validation.h"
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

  // The frame's rows, its descriptors appended to `descriptors` (the rows
  // hold their offsets); its loops with their new ids.
  Result<std::vector<LoopRecord>> Insert(const FrameRecord& frame, const FrameLandmarks& landmarks,
                                         DescriptorFile& descriptors);

  // Records the descriptor file's new committed end, in the transaction that commits it.
  Status SetDescriptorEnd(std::int64_t end);

 private:
  struct Statements;
  explicit FrameInserter(std::unique_ptr<Statements> statements);

  Result<std::int64_t> RobotRow(const RobotId& robot);
  Status InsertScene(const FrameRecord& frame, std::int64_t robot_row);
  Status InsertObjects(const Decision& decision, const FrameLandmarks& landmarks, DescriptorFile& descriptors);
  Status Promote(const Decision& decision, const FrameLandmarks& landmarks);
  Status InsertAssignments(const Decision& decision);
  Result<double> Rehearse(const FrameRecord& frame, std::int64_t robot_row);
  Status CheckLoopScene(const StoredScene& scene, const Loop& loop);
  Result<LoopRecord> InsertLoop(const FrameRecord& frame, const Loop& loop, SceneId query, double query_capture_time);

  std::unique_ptr<Statements> statements_;
  std::vector<std::uint8_t> scratch_;       // a non-continuous descriptor matrix is copied here
};

}  // namespace placerec::storage
