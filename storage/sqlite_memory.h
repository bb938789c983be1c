// SQLite's own memory in this process, reported beside the index's so that
// resident memory can be accounted for (GetStats, scripts/soak.sh): it grows
// as each connection's page cache fills towards its cache_size (32 MB for a
// writer, sqlite_store.cc; SQLite's default 2 MB for a reader) and then stays.
// Thread-safe.
#pragma once

#include <cstdint>

namespace placerec::storage {

// Bytes SQLite holds on its heap now, every connection of every open map
// together: page caches, schemas, prepared statements (sqlite3_memory_used).
std::int64_t SqliteMemoryBytes();

}  // namespace placerec::storage
