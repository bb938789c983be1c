#include "storage/sqlite_memory.h"

#include <sqlite3.h>

namespace placerec::storage {

std::int64_t SqliteMemoryBytes() { return static_cast<std::int64_t>(sqlite3_memory_used()); }

}  // namespace placerec::storage
