// RebuildIndex: the stored decisions replayed into an empty place
// database. The descriptors stay in the descriptor file's mapping, which the
// database adopts (no copy into fresh memory, the most of a rebuild's time
// on a VM before); one thread reads the rows (ForEachDecision) and copies
// what is not in the file (rows of schema version 1) into the database's
// memory (PrepareRestore) while the caller's thread restores them.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "storage/store.h"

namespace placerec {
namespace {

// Decisions are handed over in batches: one lock and one wake-up per
// batch, not per decision (the hand-off was 8% of a rebuild's profile).
constexpr std::size_t kBatchDecisions = 32;
// Batches read but not yet restored; bounds the memory between the two threads.
constexpr std::size_t kBatchesInFlight = 4;

using Batch = std::vector<Decision>;

// A bounded hand-off from the reading thread to the restoring one.
// Thread-safe: mutex_ guards queue_ and closed_.
class DecisionQueue {
 public:
  // Blocks while full.
  void Push(Batch&& batch) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return queue_.size() < kBatchesInFlight; });
    queue_.push_back(std::move(batch));
    not_empty_.notify_one();
  }
  // No more pushes.
  void Close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_one();
  }
  // The next batch; nullopt once closed and drained.
  std::optional<Batch> Pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !queue_.empty(); });
    if (queue_.empty()) return std::nullopt;
    Batch batch = std::move(queue_.front());
    queue_.pop_front();
    not_full_.notify_one();
    return batch;
  }

 private:
  std::mutex mutex_;
  std::condition_variable not_full_;
  std::condition_variable not_empty_;
  std::deque<Batch> queue_;     // guarded by mutex_
  bool closed_ = false;         // guarded by mutex_
};

void Tally(const Decision& decision, RebuildReport& report) {
  ++report.scenes;
  report.objects += static_cast<std::int64_t>(decision.scene.objects.size());
  report.index_objects += static_cast<std::int64_t>(decision.landmark_of.size());
  for (const StoredObject& o : decision.scene.objects) report.descriptors += o.descriptors.rows;
  report.loops += static_cast<std::int64_t>(decision.loops.size());
}

}  // namespace

Result<RebuildReport> RebuildIndex(Store& store, PlaceDatabase& database) {
  if (database.stats().scenes != 0) {
    return Status(StatusCode::kFailedPrecondition, "RebuildIndex needs an empty place database");
  }
  const auto start = std::chrono::steady_clock::now();
  DecisionQueue queue;
  Status read;
  std::thread reader([&] {
    Batch batch;
    read = store.ForEachDecision(
        [&](Decision&& decision) {
          database.PrepareRestore(decision);
          batch.push_back(std::move(decision));
          if (batch.size() == kBatchDecisions) queue.Push(std::exchange(batch, {}));
          return Status::Ok();
        },
        [&](ExternalDescriptorMemory mapped) { database.AdoptDescriptorMemory(std::move(mapped)); });
    if (!batch.empty()) queue.Push(std::move(batch));
    queue.Close();
  });
  RebuildReport report;
  while (std::optional<Batch> batch = queue.Pop()) {
    for (Decision& decision : *batch) {
      Tally(decision, report);
      database.Restore(std::move(decision));
    }
  }
  reader.join();
  if (!read.ok()) return read;  // the database holds what came before the error: discard it
  read = store.ForEachRehearsal([&](const RehearsalRecord& r) {
    database.RestoreRehearsal(r.robot, r.capture_time, r.into);
    ++report.rehearsals;
    return Status::Ok();
  });
  if (!read.ok()) return read;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const PlaceDatabaseStats stats = database.stats();
  spdlog::info(
      "storage: rebuilt the index in {:.2f} s: {} scenes, {} objects ({} index objects), {} descriptors, {} loops; "
      "{} rehearsals; {} landmarks, {} robots, {:.1f} MB in memory",
      report.seconds, report.scenes, report.objects, report.index_objects, report.descriptors, report.loops,
      report.rehearsals,
      stats.landmarks, stats.robots, static_cast<double>(stats.memory_bytes) / 1e6);
  return report;
}

}  // namespace placerec
