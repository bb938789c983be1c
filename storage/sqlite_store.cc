// SqliteStore: the Store of store.h on one SQLite file and its descriptor
// file. Opening checks the database read-only first (schema.h), then opens
// the writer's connection, switches to WAL, migrates, opens (or creates) the
// descriptor file the database names and starts the writer; reads go
// through a pool of read-only connections.
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include <spdlog/spdlog.h>

#include "storage/descriptor_file.h"
#include "storage/frame_inserter.h"
#include "storage/frame_validation.h"
#include "storage/frame_writer.h"
#include "storage/scene_deleter.h"
#include "storage/descriptor_space.h"
#include "storage/read_pool.h"
#include "storage/schema.h"
#include "storage/sqlite_handle.h"
#include "storage/store.h"

namespace placerec {
namespace {

using storage::Connection;

std::int64_t FileBytes(const std::string& path) {
  std::error_code error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, error);
  return error ? 0 : static_cast<std::int64_t>(bytes);
}

// Thread-safe (store.h): writes go through the FrameWriter's queue, reads
// through the ReadPool; neither member changes after construction.
class SqliteStore final : public Store {
 public:
  SqliteStore(std::string path, std::unique_ptr<storage::FrameWriter> writer,
              std::unique_ptr<storage::ReadPool> readers)
      : path_(std::move(path)), writer_(std::move(writer)), readers_(std::move(readers)) {}

  Result<FrameWritten> WriteFrame(FrameRecord frame) override {
    Result<storage::FrameLandmarks> landmarks = storage::ValidateFrame(frame);
    if (!landmarks.ok()) return landmarks.status();
    return writer_->Write(std::move(frame), std::move(*landmarks));
  }

  using Store::ForEachDecision;
  Status ForEachDecision(const std::function<Status(Decision&&)>& visit,
                         const std::function<void(ExternalDescriptorMemory)>& adopt) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->decisions().ForEach(visit, adopt);
  }

  Status ForEachRehearsal(const std::function<Status(const RehearsalRecord&)>& visit) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->decisions().ForEachRehearsal(visit);
  }

  Result<SceneDetails> GetScene(SceneId id) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->operator_reads().GetScene(id);
  }

  Result<std::vector<SceneSummary>> ListScenes(const RobotId& robot, SceneId after, int limit) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->operator_reads().ListScenes(robot, after, limit);
  }

  Result<std::vector<LoopRecord>> ListLoops(const LoopFilter& filter) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->operator_reads().ListLoops(filter);
  }

  Result<std::vector<RobotSummary>> ListRobots(int limit) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->operator_reads().ListRobots(limit);
  }

  Result<StoreCounts> Counts() override {
    Result<StoreCounts> counts = [&] {
      storage::ReadPool::Lease reader = readers_->Acquire();
      return reader->operator_reads().Counts();
    }();
    if (!counts.ok()) return counts;
    counts->file_bytes = FileBytes(path_);
    counts->wal_bytes = FileBytes(path_ + "-wal");
    counts->descriptor_file_bytes = FileBytes(storage::DescriptorFilePath(path_));
    return counts;
  }

  Result<ScenesDeleted> DeleteScenes(std::vector<SceneId> ids) override { return writer_->Delete(std::move(ids)); }

  Result<std::vector<SceneId>> SelectScenes(const SceneSelection& selection) override {
    storage::ReadPool::Lease reader = readers_->Acquire();
    return reader->operator_reads().SelectScenes(selection);
  }

  Status Flush() override { return writer_->Flush(); }

 private:
  const std::string path_;
  // The writer is destroyed last: its connection's close checkpoints and removes the -wal.
  std::unique_ptr<storage::FrameWriter> writer_;
  std::unique_ptr<storage::ReadPool> readers_;
};

// Pragmas of the writer's connection. The page size applies to a new file
// only and must come before the WAL switch (which writes the header).
Status ConfigureWriter(Connection& connection, const SqliteStoreOptions& options, bool new_file) {
  if (new_file) {
    if (Status s = connection.Exec("PRAGMA page_size = 32768"); !s.ok()) return s;
    static_assert(storage::kPageSize == 32768, "the pragma above spells kPageSize");
  }
  Result<std::string> mode = connection.QueryText("PRAGMA journal_mode = WAL");
  if (!mode.ok()) return mode.status();
  if (*mode != "wal") {
    return Status(StatusCode::kFailedPrecondition,
                  connection.path() + ": cannot switch to WAL (journal mode is " + *mode + ")");
  }
  if (Status s = connection.Exec(options.sync == SyncMode::kFull ? "PRAGMA synchronous = FULL"
                                                                 : "PRAGMA synchronous = NORMAL");
      !s.ok()) {
    return s;
  }
  if (Status s = connection.Exec("PRAGMA foreign_keys = ON"); !s.ok()) return s;
  // 32 MB of page cache: a group of 64 frames (~5 MB) is built in memory before it reaches the WAL.
  if (Status s = connection.Exec("PRAGMA cache_size = -32768"); !s.ok()) return s;
  const int rc = sqlite3_wal_autocheckpoint(connection.get(), options.wal_autocheckpoint_pages);
  return storage::SqliteStatus(connection.get(), rc, "wal_autocheckpoint");
}

// The descriptor file the database names, or, when it names none yet (a
// new database, or one migrated from version 1), a new one, named in the
// database only once the file is durable.
Result<storage::DescriptorFile> OpenDescriptorFile(Connection& connection) {
  const std::string path = storage::DescriptorFilePath(connection.path());
  Result<std::int64_t> named = connection.QueryInt("SELECT count(*) FROM descriptor_file");
  if (!named.ok()) return named.status();
  if (*named == 1) {
    Result<std::int64_t> file_id = connection.QueryInt("SELECT file_id FROM descriptor_file");
    Result<std::int64_t> end = connection.QueryInt("SELECT end_offset FROM descriptor_file");
    for (const Result<std::int64_t>* r : {&file_id, &end}) {
      if (!r->ok()) return r->status();
    }
    return storage::DescriptorFile::Open(path, storage::DescriptorFileState{*file_id, *end});
  }
  Result<storage::DescriptorFile> file = storage::DescriptorFile::Create(path);
  if (!file.ok()) return file.status();
  Result<storage::Statement> insert = storage::Statement::Prepare(
      connection, "INSERT INTO descriptor_file(id, file_id, end_offset) VALUES (1, ?1, ?2)");
  if (!insert.ok()) return insert.status();
  storage::StatementUse use(*insert);
  if (Status s = use.Bind(1, file->file_id()).Bind(2, file->end()).Run(); !s.ok()) return s;
  return file;
}

}  // namespace

Status SqliteStoreOptions::Validate() const {
  if (path.empty()) return InvalidArgumentError("storage path is empty");
  if (busy_timeout_ms < 0) return InvalidArgumentError("busy_timeout_ms must be >= 0");
  if (max_frames_per_transaction < 1) return InvalidArgumentError("max_frames_per_transaction must be >= 1");
  if (max_queued_frames < 1) return InvalidArgumentError("max_queued_frames must be >= 1");
  if (read_connections < 1 || read_connections > 64) return InvalidArgumentError("read_connections must be in [1, 64]");
  if (wal_autocheckpoint_pages < 0) return InvalidArgumentError("wal_autocheckpoint_pages must be >= 0 (0: off)");
  if (wal_truncate_bytes < 0) return InvalidArgumentError("wal_truncate_bytes must be >= 0");
  return Status::Ok();
}

Result<std::unique_ptr<Store>> OpenSqliteStore(const SqliteStoreOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  std::error_code error;
  const std::string path = std::filesystem::absolute(options.path, error).string();
  if (error) return InvalidArgumentError("storage path " + options.path + ": " + error.message());
  const int newest = storage::Migrations().back().version;
  Result<storage::ExistingFile> file = storage::InspectFile(
      path, options.full_integrity_check ? storage::IntegrityCheck::kFull : storage::IntegrityCheck::kQuick, newest,
      options.busy_timeout_ms);
  if (!file.ok()) return file.status();
  if (!file->exists) {
    // Another database's descriptors where this one's would go: refused before anything is created.
    if (Status s = storage::DescriptorFile::CheckReplaceable(storage::DescriptorFilePath(path)); !s.ok()) return s;
  }

  Result<Connection> connection = Connection::Open(path, storage::OpenMode::kReadWriteCreate, options.busy_timeout_ms);
  if (!connection.ok()) return connection.status();
  if (Status s = ConfigureWriter(*connection, options, !file->exists); !s.ok()) return s;
  if (Status s = storage::Migrate(*connection, storage::Migrations()); !s.ok()) return s;
  Result<storage::DescriptorFile> descriptors = OpenDescriptorFile(*connection);
  if (!descriptors.ok()) return descriptors.status();
  Result<storage::FrameInserter> inserter = storage::FrameInserter::Prepare(*connection);
  if (!inserter.ok()) return inserter.status();
  Result<storage::SceneDeleter> deleter = storage::SceneDeleter::Prepare(*connection);
  if (!deleter.ok()) return deleter.status();
  Result<storage::DescriptorSpace> space = storage::DescriptorSpace::Prepare(*connection);
  if (!space.ok()) return space.status();
  Result<std::unique_ptr<storage::ReadPool>> readers =
      storage::ReadPool::Open(path, options.read_connections, options.busy_timeout_ms);
  if (!readers.ok()) return readers.status();

  const storage::FrameWriterOptions writer_options{options.max_frames_per_transaction, options.max_queued_frames,
                                                   options.wal_truncate_bytes, options.busy_timeout_ms};
  auto writer = std::make_unique<storage::FrameWriter>(
      std::move(*connection), storage::WriterStatements{std::move(*inserter), std::move(*deleter), std::move(*space)},
      std::move(*descriptors), writer_options);
  spdlog::info("storage: opened {} ({}, schema version {}, synchronous {})", path,
               file->exists ? "existing" : "new", newest, options.sync == SyncMode::kFull ? "FULL" : "NORMAL");
  return std::unique_ptr<Store>(std::make_unique<SqliteStore>(path, std::move(writer), std::move(*readers)));
}

}  // namespace placerec
