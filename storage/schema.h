// The placerec SQLite schema and its migrations, keyed on PRAGMA
// user_version (storage/README.md has the table of tables). Also the checks
// made on an existing file before anything writes to it.
//
//   Result<ExistingFile> file = InspectFile(path, IntegrityCheck::kQuick, busy_timeout_ms);
//   ... open the read-write connection, switch to WAL ...
//   Status s = Migrate(connection, Migrations());
//
// Thread-compatible functions.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/place_types.h"
#include "core/status.h"
#include "storage/sqlite_handle.h"

namespace placerec::storage {

// PRAGMA application_id of a placerec database: "PlRc".
inline constexpr std::int32_t kApplicationId = 0x506c5263;

// Page size of a new database. 32 KiB: most objects' descriptors (~60 x
// 128 bytes) sit in their leaf page rather than in a chain of overflow
// pages, and start-up walks 8 times fewer pages than with 4 KiB. Measured
// at 10,000 scenes (storage/README.md, "Choices measured"): quick_check 0.6-0.9 s against 2.1 s
// with 4 KiB, Counts 0.1 s against 0.3 s, the same read time for the
// rebuild, for 11% more bytes on disk; 64 KiB was no better than 32.
inline constexpr int kPageSize = 32768;

// An object's row id is scene * kObjectsPerScene + index, so that the
// objects table is stored in (scene, index) order and one scene's objects
// are one range of the primary key.
inline constexpr std::int64_t kObjectsPerScene = 65536;
inline constexpr std::int64_t kMaxSceneId = (std::int64_t{1} << 46);

inline std::int64_t ObjectRowId(const ObjectKey& key) { return key.scene.value * kObjectsPerScene + key.index; }
inline ObjectKey ObjectKeyOfRow(std::int64_t row) {
  return ObjectKey{SceneId{row / kObjectsPerScene}, static_cast<int>(row % kObjectsPerScene)};
}

// One step of the schema: its statements run in the migration transaction
// and the last one sets PRAGMA user_version to `version` (checked).
struct Migration {
  int version = 0;
  const char* what = "";
  std::vector<const char*> statements;
};

// Every step, version 1 first. The newest version is Migrations().back().version.
const std::vector<Migration>& Migrations();

// What InspectFile found at the path.
struct ExistingFile {
  bool exists = false;      // false: no file, or an empty one (a new database)
  int schema_version = 0;   // PRAGMA user_version of a placerec database
};

enum class IntegrityCheck { kQuick, kFull };

// Looks at `path` through a read-only connection, writing nothing to it
// (WAL: SQLite may create its -shm beside it), and refuses:
// not SQLite (FAILED_PRECONDITION), SQLite but not placerec (tables, or
// another application_id: FAILED_PRECONDITION), a schema newer than
// `newest_version` (FAILED_PRECONDITION), a failed quick_check /
// integrity_check or unreadable pages (DATA_LOSS).
Result<ExistingFile> InspectFile(const std::string& path, IntegrityCheck check, int newest_version,
                                 int busy_timeout_ms);

// Applies the steps above the file's user_version in one write transaction:
// all of them or none. FAILED_PRECONDITION for a version above the newest.
Status Migrate(Connection& connection, std::span<const Migration> migrations);

}  // namespace placerec::storage
