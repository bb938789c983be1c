// RebuildIndex: the stored decisions replayed into an empty place
// database. One thread reads and decodes them (ForEachDecision) and moves
// their descriptors into the database's memory (PrepareRestore) while the
// caller's thread restores them: SQLite's read and the first touch of fresh
// memory, most of a rebuild's time on a VM, overlap Restore's range-tree
// inserts.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>

#include "storage/store.h"

namespace placerec {
namespace {

// Decisions read but not yet restored; bounds the memory between the two threads.
constexpr std::size_t kDecisionsInFlight = 64;

// A bounded hand-off from the reading thread to the restoring one.
// Thread-safe: mutex_ guards queue_ and closed_.
class DecisionQueue {
 public:
  // Blocks while full.
  void Push(Decision&& decision) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return queue_.size() < kDecisionsInFlight; });
    queue_.push_back(std::move(decision));
    not_empty_.notify_one();
  }
  // No more pushes.
  void Close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_one();
  }
  // The next decision; nullopt once closed and drained.
  std::optional<Decision> Pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !queue_.empty(); });
    if (queue_.empty()) return std::nullopt;
    Decision decision = std::move(queue_.front());
    queue_.pop_front();
    not_full_.notify_one();
    return decision;
  }

 private:
  std::mutex mutex_;
  std::condition_variable not_full_;
  std::condition_variable not_empty_;
  std::deque<Decision> queue_;  // guarded by mutex_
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
    read = store.ForEachDecision([&](Decision&& decision) {
      database.PrepareRestore(decision);
      queue.Push(std::move(decision));
      return Status::Ok();
    });
    queue.Close();
  });
  RebuildReport report;
  while (std::optional<Decision> decision = queue.Pop()) {
    Tally(*decision, report);
    database.Restore(std::move(*decision));
  }
  reader.join();
  if (!read.ok()) return read;  // the database holds what came before the error: discard it
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const PlaceDatabaseStats stats = database.stats();
  spdlog::info(
      "storage: rebuilt the index in {:.2f} s: {} scenes, {} objects ({} index objects), {} descriptors, {} loops; "
      "{} landmarks, {} robots, {:.1f} MB in memory",
      report.seconds, report.scenes, report.objects, report.index_objects, report.descriptors, report.loops,
      stats.landmarks, stats.robots, static_cast<double>(stats.memory_bytes) / 1e6);
  return report;
}

}  // namespace placerec
