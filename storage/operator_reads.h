// The operators' reads (GetScene, ListScenes, ListLoops, ListRobots, Counts), each in
// one read transaction on a read-only connection: WAL gives it a snapshot
// and it never waits for the writer.
//
// Thread-compatible: one per read connection, used by the holder of its lease.
#pragma once

#include <memory>
#include <vector>

#include "storage/sqlite_handle.h"
#include "storage/store.h"

namespace placerec::storage {

// Most rows one list call returns.
inline constexpr int kMaxListLimit = 10000;

class OperatorReads {
 public:
  // Prepares the statements once; `connection` must outlive this.
  static Result<OperatorReads> Prepare(Connection& connection);
  OperatorReads(OperatorReads&&) noexcept;
  OperatorReads& operator=(OperatorReads&&) noexcept;
  ~OperatorReads();

  Result<SceneDetails> GetScene(SceneId id);
  Result<std::vector<SceneSummary>> ListScenes(const RobotId& robot, SceneId after, int limit);
  Result<std::vector<LoopRecord>> ListLoops(const LoopFilter& filter);
  Result<std::vector<RobotSummary>> ListRobots(int limit);
  // Rows only; the file sizes are the caller's.
  Result<StoreCounts> Counts();
  Result<std::vector<SceneId>> SelectScenes(const SceneSelection& selection);

 private:
  struct Statements;
  OperatorReads(Connection& connection, std::unique_ptr<Statements> statements);

  Result<std::vector<ObjectSummary>> Objects(SceneId id);
  Status LoopPairs(std::int64_t loop_id, std::vector<ObjectPair>& pairs);

  Connection* connection_;  // not owned
  std::unique_ptr<Statements> statements_;
};

}  // namespace placerec::storage
