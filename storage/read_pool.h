// The read-only connections that serve operator reads and ForEachDecision,
// each with its statements prepared once. In WAL mode a reader works on a
// snapshot and never waits for the writer.
//
//   ReadPool::Lease reader = pool.Acquire();     // waits while all are in use
//   Result<SceneDetails> scene = reader->operator_reads().GetScene(id);
//
// ReadPool is thread-safe (mutex_ guards free_); a ReadConnection is used
// by the holder of its lease only.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "storage/decision_reader.h"
#include "storage/operator_reads.h"
#include "storage/sqlite_handle.h"

namespace placerec::storage {

class ReadConnection {
 public:
  static Result<std::unique_ptr<ReadConnection>> Open(const std::string& path, int busy_timeout_ms);
  explicit ReadConnection(Connection connection);  // use Open: the statements are prepared there

  OperatorReads& operator_reads() { return *operator_reads_; }
  DecisionReader& decisions() { return *decisions_; }

 private:
  Connection connection_;
  std::optional<OperatorReads> operator_reads_;  // set by Open; uses connection_
  std::optional<DecisionReader> decisions_;      // set by Open; uses connection_
};

class ReadPool {
 public:
  static Result<std::unique_ptr<ReadPool>> Open(const std::string& path, int connections, int busy_timeout_ms);

  // A connection lent to one caller, given back on scope exit.
  class Lease {
   public:
    Lease(ReadPool& pool, ReadConnection& connection) : pool_(&pool), connection_(&connection) {}
    ~Lease() { pool_->GiveBack(*connection_); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ReadConnection* operator->() const { return connection_; }

   private:
    ReadPool* pool_;
    ReadConnection* connection_;
  };

  Lease Acquire();

 private:
  void GiveBack(ReadConnection& connection);

  std::vector<std::unique_ptr<ReadConnection>> connections_;  // fixed after Open
  std::mutex mutex_;
  std::condition_variable freed_;
  std::vector<ReadConnection*> free_;  // guarded by mutex_
};

}  // namespace placerec::storage
