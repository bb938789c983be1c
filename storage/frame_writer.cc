#include "storage/frame_writer.h"

#include <filesystem>
#include <optional>
#include <utility>

#include <spdlog/spdlog.h>

namespace placerec::storage {

FrameWriter::FrameWriter(Connection connection, WriterStatements statements, DescriptorFile descriptors,
                         const FrameWriterOptions& options)
    : options_(options),
      wal_path_(connection.path() + "-wal"),
      connection_(std::move(connection)),
      sql_(std::move(statements)),
      descriptors_(std::move(descriptors)),
      committed_descriptor_end_(descriptors_.end()),
      thread_([this] { Run(); }) {}

FrameWriter::~FrameWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_.notify_one();
  thread_.join();
}

Result<FrameWritten> FrameWriter::Write(FrameRecord frame, FrameLandmarks landmarks) {
  std::future<Result<FrameWritten>> done;
  {
    std::lock_guard lock(mutex_);
    if (queued_frames_now_ >= static_cast<std::size_t>(options_.max_queued_frames)) {
      return ResourceExhaustedError("the storage writer queue is full (" + std::to_string(queued_frames_now_) +
                                    " frames waiting for their commit); retry later");
    }
    auto& pending = std::get<Pending>(queue_.emplace_back(Pending{std::move(frame), std::move(landmarks), {}}));
    done = pending.done.get_future();
    ++queued_frames_now_;
    ++queued_;
  }
  work_.notify_one();
  return done.get();
}

Result<ScenesDeleted> FrameWriter::Delete(std::vector<SceneId> ids) {
  std::future<Result<ScenesDeleted>> done;
  {
    std::lock_guard lock(mutex_);
    auto& pending = std::get<PendingDeletion>(queue_.emplace_back(PendingDeletion{std::move(ids), {}}));
    done = pending.done.get_future();
    ++queued_;
  }
  work_.notify_one();
  return done.get();
}

Status FrameWriter::Flush() {
  std::unique_lock lock(mutex_);
  const std::uint64_t target = queued_;
  answered_cv_.wait(lock, [&] { return answered_ >= target; });
  return Status::Ok();
}

void FrameWriter::Run() {
  for (;;) {
    Work work = TakeWork();
    std::size_t answered = 0;
    if (work.deletion) {
      work.deletion->done.set_value(CommitDeletion(work.deletion->ids));
      answered = 1;
    } else if (!work.frames.empty()) {
      CommitGroup(work.frames);
      answered = work.frames.size();
    } else {
      return;
    }
    {
      std::lock_guard lock(mutex_);
      answered_ += answered;
    }
    answered_cv_.notify_all();
    TruncateWalIfLarge();
  }
}

FrameWriter::Work FrameWriter::TakeWork() {
  std::unique_lock lock(mutex_);
  work_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
  Work work;
  if (!queue_.empty() && std::holds_alternative<PendingDeletion>(queue_.front())) {
    work.deletion = std::move(std::get<PendingDeletion>(queue_.front()));
    queue_.pop_front();
    return work;
  }
  while (!queue_.empty() && std::holds_alternative<Pending>(queue_.front()) &&
         work.frames.size() < static_cast<std::size_t>(options_.max_frames_per_transaction)) {
    work.frames.push_back(std::move(std::get<Pending>(queue_.front())));
    queue_.pop_front();
    --queued_frames_now_;
  }
  return work;
}

// One transaction; the scenes count as deleted for later frames once it commits.
Result<ScenesDeleted> FrameWriter::CommitDeletion(const std::vector<SceneId>& ids) {
  Result<Transaction> transaction = Transaction::Begin(connection_, TransactionKind::kImmediate);
  if (!transaction.ok()) return transaction.status();
  Result<ScenesDeleted> deleted = sql_.deleter.Delete(ids, sql_.space);
  if (!deleted.ok()) {
    spdlog::warn("storage: deleting {} scenes failed: {}", ids.size(), deleted.status().ToString());
    return deleted.status();
  }
  if (Status s = transaction->Commit(); !s.ok()) return s;
  for (const SceneId id : deleted->scenes) deleted_.Add(id);
  return deleted;
}

Result<std::vector<LoopRecord>> FrameWriter::WriteInSavepoint(const Pending& pending) {
  const std::int64_t descriptors_start = descriptors_.end();
  Result<std::vector<LoopRecord>> loops = InsertInSavepoint(pending);
  if (!loops.ok()) descriptors_.Rewind(descriptors_start);
  return loops;
}

Result<std::vector<LoopRecord>> FrameWriter::InsertInSavepoint(const Pending& pending) {
  Result<Savepoint> savepoint = Savepoint::Begin(connection_);
  if (!savepoint.ok()) return savepoint.status();
  Result<std::vector<LoopRecord>> loops =
      sql_.inserter.Insert(pending.frame, pending.landmarks, descriptors_, sql_.space, deleted_);
  if (!loops.ok()) return loops.status();  // the savepoint's destructor rolls the frame back
  if (Status s = savepoint->Release(); !s.ok()) return s;
  return loops;
}

// Answers each frame of the group once its fate is known: every frame the
// commit made durable gets its loops and the group's size; a frame that
// failed alone gets its own error; when the transaction is lost (SQLite
// rolled it back after an I/O error, or COMMIT failed) the others get that error.
void FrameWriter::CommitGroup(std::vector<Pending>& group) {
  std::vector<std::optional<Result<std::vector<LoopRecord>>>> outcomes(group.size());
  Status lost;
  Result<Transaction> transaction = Transaction::Begin(connection_, TransactionKind::kImmediate);
  if (!transaction.ok()) lost = transaction.status();
  for (std::size_t i = 0; i < group.size() && lost.ok(); ++i) {
    outcomes[i] = WriteInSavepoint(group[i]);
    if (!outcomes[i]->ok() && !connection_.InTransaction()) {
      lost = outcomes[i]->status();
      outcomes[i].reset();
    }
  }
  if (lost.ok()) lost = CommitDescriptors();
  if (lost.ok()) lost = transaction->Commit();
  if (lost.ok()) {
    committed_descriptor_end_ = descriptors_.end();
  } else {
    descriptors_.Rewind(committed_descriptor_end_);
  }
  int committed = 0;
  for (std::size_t i = 0; i < group.size(); ++i) {
    if (!outcomes[i] || outcomes[i]->ok()) {
      if (lost.ok()) {
        ++committed;
      } else {
        outcomes[i] = lost;
      }
    }
  }
  if (!lost.ok()) {
    spdlog::warn("storage: a transaction of {} frames was not committed: {}", group.size(), lost.ToString());
  }
  for (std::size_t i = 0; i < group.size(); ++i) {
    if (!outcomes[i]->ok()) {
      group[i].done.set_value(outcomes[i]->status());
      continue;
    }
    group[i].done.set_value(FrameWritten{std::move(outcomes[i]->value()), committed});
  }
}

// The group's descriptors durable (appended or written into free
// extents), then the file's end recorded in the transaction when it moved
// (descriptor_file.h: every committed offset points at synced bytes).
Status FrameWriter::CommitDescriptors() {
  if (Status s = descriptors_.Sync(); !s.ok()) return s;
  if (descriptors_.end() == committed_descriptor_end_) return Status::Ok();
  return sql_.inserter.SetDescriptorEnd(descriptors_.end());
}

// Non-blocking: a reader still using the WAL makes the checkpoint give up
// (busy timeout 0 for it) rather than stall the frames queued behind it;
// the next commit tries again.
void FrameWriter::TruncateWalIfLarge() {
  std::error_code error;
  const std::uintmax_t wal_bytes = std::filesystem::file_size(wal_path_, error);
  if (error || static_cast<std::int64_t>(wal_bytes) <= options_.wal_truncate_bytes) return;
  sqlite3* db = connection_.get();
  sqlite3_busy_timeout(db, 0);
  int wal_frames = 0;
  int checkpointed = 0;
  const int rc = sqlite3_wal_checkpoint_v2(db, nullptr, SQLITE_CHECKPOINT_TRUNCATE, &wal_frames, &checkpointed);
  sqlite3_busy_timeout(db, options_.busy_timeout_ms);
  if (rc != SQLITE_OK && rc != SQLITE_BUSY) {
    spdlog::warn("storage: checkpoint(TRUNCATE) of a {} byte WAL failed: {}", wal_bytes,
                 SqliteStatus(db, rc, "wal_checkpoint").ToString());
  }
}

}  // namespace placerec::storage
