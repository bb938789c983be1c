// The single writer thread and its group commit. WriteFrame enqueues a
// validated frame and waits; the thread takes up to
// max_frames_per_transaction queued frames into one BEGIN IMMEDIATE
// transaction, one SAVEPOINT per frame (a frame that fails is rolled back
// alone, its descriptors rewound), makes the group's descriptors durable
// (descriptor_file.h: fdatasync before COMMIT), records the file's new end,
// commits, and only then answers each caller. When the commit fails, every
// frame of the group gets the error and the descriptor file goes back to
// its committed end. After answering, it
// checkpoints the WAL with TRUNCATE once the -wal file is over
// wal_truncate_bytes. A deletion (Delete) waits in the same queue, in
// order, and gets a transaction of its own; the frames after it drop what
// they say of the scenes it deleted (frame_inserter.h).
//
//   FrameWriter writer(std::move(connection), WriterStatements{...}, std::move(descriptor_file), options);
//   Result<FrameWritten> written = writer.Write(std::move(frame), landmarks);
//   Result<ScenesDeleted> deleted = writer.Delete({SceneId{7}});
//
// Thread-safe: Write and Flush may be called from any thread at once.
// mutex_ guards the queue and the counters; the connection, the inserter
// and the descriptor file belong to the writer thread.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <mutex>
#include <string>
#include <optional>
#include <thread>
#include <variant>
#include <vector>

#include "storage/descriptor_file.h"
#include "storage/descriptor_space.h"
#include "storage/frame_inserter.h"
#include "storage/scene_deleter.h"
#include "storage/frame_validation.h"
#include "storage/sqlite_handle.h"
#include "storage/store.h"

namespace placerec::storage {

struct FrameWriterOptions {
  int max_frames_per_transaction = 64;         // frames taken from the queue per transaction
  int max_queued_frames = 256;                 // Write answers RESOURCE_EXHAUSTED beyond this
  std::int64_t wal_truncate_bytes = 64 << 20;  // checkpoint(TRUNCATE) when the -wal is larger after a commit
  int busy_timeout_ms = 5000;                  // the connection's busy timeout, restored after a checkpoint
};

// The writer's prepared SQL, all on its connection.
struct WriterStatements {
  FrameInserter inserter;
  SceneDeleter deleter;
  DescriptorSpace space;
};

class FrameWriter {
 public:
  FrameWriter(Connection connection, WriterStatements statements, DescriptorFile descriptors,
              const FrameWriterOptions& options);
  // Commits what is queued, then stops the thread; the connection closes
  // last (its close checkpoints and removes the -wal).
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Queues the frame and returns once the transaction holding it has
  // committed (or failed). RESOURCE_EXHAUSTED at once when the queue is full.
  Result<FrameWritten> Write(FrameRecord frame, FrameLandmarks landmarks);

  // Queues a deletion of scenes and returns once its transaction has
  // committed (or failed). Not bounded by max_queued_frames: retention
  // must be able to free room when the queue is full.
  Result<ScenesDeleted> Delete(std::vector<SceneId> ids);

  // Returns once every frame and deletion queued before the call has been answered.
  Status Flush();

 private:
  struct Pending {
    FrameRecord frame;
    FrameLandmarks landmarks;
    std::promise<Result<FrameWritten>> done;
  };
  struct PendingDeletion {
    std::vector<SceneId> ids;
    std::promise<Result<ScenesDeleted>> done;
  };
  // What the thread takes at once: the frames at the head of the queue, or
  // the deletion there; neither once stopping with nothing queued.
  struct Work {
    std::vector<Pending> frames;
    std::optional<PendingDeletion> deletion;
  };

  void Run();
  Work TakeWork();
  void CommitGroup(std::vector<Pending>& group);
  Result<ScenesDeleted> CommitDeletion(const std::vector<SceneId>& ids);
  Result<std::vector<LoopRecord>> WriteInSavepoint(const Pending& pending);  // rewinds the descriptors on failure
  Result<std::vector<LoopRecord>> InsertInSavepoint(const Pending& pending);
  Status CommitDescriptors();
  void TruncateWalIfLarge();

  const FrameWriterOptions options_;
  const std::string wal_path_;
  Connection connection_;   // writer thread only
  WriterStatements sql_;    // writer thread only
  RecentlyDeleted deleted_;  // writer thread only
  DescriptorFile descriptors_;           // writer thread only
  std::int64_t committed_descriptor_end_;  // writer thread only: the end the last commit recorded

  std::mutex mutex_;
  std::condition_variable work_;      // the writer waits for frames or stopping_
  std::condition_variable answered_cv_;  // Flush waits for answered_
  std::deque<std::variant<Pending, PendingDeletion>> queue_;  // guarded by mutex_
  std::size_t queued_frames_now_ = 0;  // frames in queue_; guarded by mutex_
  std::uint64_t queued_ = 0;           // frames and deletions ever queued; guarded by mutex_
  std::uint64_t answered_ = 0;         // ever answered, in queue order; guarded by mutex_
  bool stopping_ = false;             // guarded by mutex_

  std::thread thread_;  // last: starts once everything above is ready
};

}  // namespace placerec::storage
