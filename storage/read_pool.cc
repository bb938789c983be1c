#include "storage/read_pool.h"

#include <utility>

namespace placerec::storage {

ReadConnection::ReadConnection(Connection connection) : connection_(std::move(connection)) {}

Result<std::unique_ptr<ReadConnection>> ReadConnection::Open(const std::string& path, int busy_timeout_ms) {
  Result<Connection> connection = Connection::Open(path, OpenMode::kReadOnly, busy_timeout_ms);
  if (!connection.ok()) return connection.status();
  auto reader = std::make_unique<ReadConnection>(std::move(*connection));
  // No memory map: on this VM a page fault per mapped page cost more than
  // a read() per 32 KiB page (the rebuild's read of 10,000 scenes: 2.1 s
  // mapped, 1.1 s with read()).
  if (Status s = reader->connection_.Exec("PRAGMA mmap_size = 0"); !s.ok()) return s;
  Result<OperatorReads> operator_reads = OperatorReads::Prepare(reader->connection_);
  if (!operator_reads.ok()) return operator_reads.status();
  Result<DecisionReader> decisions = DecisionReader::Prepare(reader->connection_);
  if (!decisions.ok()) return decisions.status();
  reader->operator_reads_.emplace(std::move(*operator_reads));
  reader->decisions_.emplace(std::move(*decisions));
  return reader;
}

Result<std::unique_ptr<ReadPool>> ReadPool::Open(const std::string& path, int connections, int busy_timeout_ms) {
  auto pool = std::make_unique<ReadPool>();
  for (int i = 0; i < connections; ++i) {
    Result<std::unique_ptr<ReadConnection>> reader = ReadConnection::Open(path, busy_timeout_ms);
    if (!reader.ok()) return reader.status();
    pool->free_.push_back(reader->get());
    pool->connections_.push_back(std::move(*reader));
  }
  return pool;
}

ReadPool::Lease ReadPool::Acquire() {
  std::unique_lock lock(mutex_);
  freed_.wait(lock, [&] { return !free_.empty(); });
  ReadConnection* connection = free_.back();
  free_.pop_back();
  return Lease(*this, *connection);
}

void ReadPool::GiveBack(ReadConnection& connection) {
  {
    std::lock_guard lock(mutex_);
    free_.push_back(&connection);
  }
  freed_.notify_one();
}

}  // namespace placerec::storage
