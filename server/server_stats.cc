#include "server/server_stats.h"

#include "storage/sqlite_memory.h"

namespace placerec::server {

Result<ServerStats> ReadServerStats(ServiceContext& context) {
  Result<StoreCounts> counts = context.store.Counts();
  if (!counts.ok()) return counts.status();
  ServerStats stats;
  stats.counts = *counts;
  stats.index = context.database.stats();
  context.metrics.RecordIndex(context.map, stats.index);
  stats.uptime_s = std::chrono::duration<double>(Clock::now() - context.started).count();
  stats.frames_in_flight = context.processor.in_flight();
  stats.worker_threads = context.processor.worker_threads();
  stats.limits = context.database.options().retention;
  stats.retention = context.retention.counts();
  stats.sqlite_memory_bytes = storage::SqliteMemoryBytes();
  context.metrics.RecordSqliteMemory(stats.sqlite_memory_bytes);
  context.metrics.RecordRetention(context.map, stats.limits, stats.retention);
  return stats;
}

}  // namespace placerec::server
