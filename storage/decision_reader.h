// Reads every stored decision back in increasing scene id, as
// PlaceDatabase::Restore takes them: one read snapshot, one ordered scan per
// table (scenes, objects, object_features, landmark_assignments, loops)
// merged by scene id. Descriptors come from the descriptor file, mapped
// once per pass (descriptor_file.h), or, for rows written at schema version
// 1, from their blobs. Rows that do not add up (an object without features,
// a blob of the wrong size, an offset past the committed end, rows of a
// scene that is not stored) are DATA_LOSS.
//
// Thread-compatible: one per read connection, used by the holder of its lease.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "core/places/place_database.h"
#include "storage/sqlite_handle.h"
#include "storage/store.h"

namespace placerec::storage {

class DecisionReader {
 public:
  // Prepares the statements once; `connection` must outlive this.
  static Result<DecisionReader> Prepare(Connection& connection);
  DecisionReader(DecisionReader&&) noexcept;
  DecisionReader& operator=(DecisionReader&&) noexcept;
  ~DecisionReader();

  // Stops at the first error of visit or of the read. With `adopt`,
  // descriptors from the descriptor file are views into its mapping, handed
  // to adopt first (Store::ForEachDecision); without, copies.
  Status ForEach(const std::function<Status(Decision&&)>& visit,
                 const std::function<void(ExternalDescriptorMemory)>& adopt);

  // Every stored rehearsal, robot by robot in capture order.
  Status ForEachRehearsal(const std::function<Status(const RehearsalRecord&)>& visit);

 private:
  struct Statements;
  class Scan;
  DecisionReader(Connection& connection, std::unique_ptr<Statements> statements);

  Result<std::int64_t> CommittedDescriptorEnd();

  Connection* connection_;  // not owned
  std::string descriptor_path_;
  std::unique_ptr<Statements> statements_;
};

}  // namespace placerec::storage
