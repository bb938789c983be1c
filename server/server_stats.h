// What GetStats and the web view's header report, read once for both: the
// store's counts, the in-memory index, uptime and the frames in flight.
//
//   Result<ServerStats> stats = ReadServerStats(context);
//
// Thread-safe (as the store, the database and the processor are).
#pragma once

#include "core/places/place_database.h"
#include "core/status.h"
#include "server/service_context.h"
#include "storage/retention.h"
#include "storage/store.h"

namespace placerec::server {

struct ServerStats {
  StoreCounts counts;          // rows and file sizes of the store
  PlaceDatabaseStats index;    // the in-memory index (walks every scene: poll it, not per frame)
  double uptime_s = 0.0;       // since the service started
  int frames_in_flight = 0;    // frames and queries admitted and not answered
  int worker_threads = 0;      // pipelines running at once
  RetentionOptions limits;     // --max-scenes, --max-index-bytes
  SceneRetention::Counts retention;  // evictions and forgets since the start
  std::int64_t sqlite_memory_bytes = 0;  // SQLite's heap, process-wide (storage/sqlite_memory.h)

  // The database file, its -wal and its -descriptors file.
  std::int64_t database_bytes() const {
    return counts.file_bytes + counts.wal_bytes + counts.descriptor_file_bytes;
  }
};

// Reads the figures and records the index and SQLite gauges (metrics.h).
Result<ServerStats> ReadServerStats(ServiceContext& context);

}  // namespace placerec::server
