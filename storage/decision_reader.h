// Reads every stored decision back in increasing scene id, as
// PlaceDatabase::Restore takes them: one read snapshot, one ordered scan per
// table (scenes, objects, object_features, landmark_assignments, loops)
// merged by scene id, blobs decoded straight into the descriptor matrices.
// Rows that do not add up (an object without features, a blob of the wrong
// size, rows of a scene that is not stored) are DATA_LOSS.
//
// Thread-compatible: one per read connection, used by the holder of its lease.
#pragma once

#include <functional>
#include <memory>

#include "core/place_database.h"
#include "storage/sqlite_handle.h"

namespace placerec::storage {

class DecisionReader {
 public:
  // Prepares the statements once; `connection` must outlive this.
  static Result<DecisionReader> Prepare(Connection& connection);
  DecisionReader(DecisionReader&&) noexcept;
  DecisionReader& operator=(DecisionReader&&) noexcept;
  ~DecisionReader();

  // Stops at the first error of visit or of the read.
  Status ForEach(const std::function<Status(Decision&&)>& visit);

 private:
  struct Statements;
  class Scan;
  DecisionReader(Connection& connection, std::unique_ptr<Statements> statements);

  Connection* connection_;  // not owned
  std::unique_ptr<Statements> statements_;
};

}  // namespace placerec::storage
