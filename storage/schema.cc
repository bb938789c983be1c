#include "storage/schema.h"

#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>

namespace placerec::storage {
namespace {

// Version 1. Object rows are keyed scene * 65536 + index (schema.h); the
// descriptors live apart from the object metadata so that operator reads
// of objects never page through blobs. An index object's landmark is kept
// on its row (what it is now, promotions included) and in
// landmark_assignments (which decision assigned it, in Decision order:
// what a rebuild replays).
const Migration kVersion1{
    1,
    "robots, scenes, thumbnails, objects, object_features, landmark_assignments, loops, loop_pairs",
    {
        R"sql(CREATE TABLE robots (
  id   INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE
) STRICT)sql",
        R"sql(CREATE TABLE scenes (
  id                 INTEGER PRIMARY KEY CHECK (id > 0),
  robot_id           INTEGER NOT NULL REFERENCES robots(id),
  capture_time       REAL NOT NULL,
  receive_time       REAL NOT NULL,
  width              INTEGER NOT NULL,
  height             INTEGER NOT NULL,
  sift_total         INTEGER NOT NULL,
  object_count       INTEGER NOT NULL,
  stored_descriptors INTEGER NOT NULL
) STRICT)sql",
        "CREATE INDEX scenes_by_robot ON scenes(robot_id, id)",
        R"sql(CREATE TABLE thumbnails (
  scene_id INTEGER PRIMARY KEY REFERENCES scenes(id),
  jpeg     BLOB NOT NULL
) STRICT)sql",
        R"sql(CREATE TABLE objects (
  id             INTEGER PRIMARY KEY,
  scene_id       INTEGER NOT NULL REFERENCES scenes(id),
  idx            INTEGER NOT NULL CHECK (idx >= 0 AND idx < 65536),
  sift_count     INTEGER NOT NULL CHECK (sift_count >= 0),
  bbox_x         INTEGER NOT NULL,
  bbox_y         INTEGER NOT NULL,
  bbox_width     INTEGER NOT NULL,
  bbox_height    INTEGER NOT NULL,
  area           REAL NOT NULL,
  saliency       REAL NOT NULL,
  is_index       INTEGER NOT NULL CHECK (is_index IN (0, 1)),
  landmark_scene INTEGER,
  landmark_index INTEGER,
  CHECK (id = scene_id * 65536 + idx),
  CHECK (is_index = (landmark_scene IS NOT NULL AND landmark_index IS NOT NULL))
) STRICT)sql",
        R"sql(CREATE TABLE object_features (
  object_id   INTEGER PRIMARY KEY REFERENCES objects(id),
  descriptors BLOB NOT NULL,
  keypoints   BLOB NOT NULL
) STRICT)sql",
        R"sql(CREATE TABLE landmark_assignments (
  decision_scene INTEGER NOT NULL REFERENCES scenes(id),
  position       INTEGER NOT NULL,
  object_scene   INTEGER NOT NULL,
  object_index   INTEGER NOT NULL,
  landmark_scene INTEGER NOT NULL,
  landmark_index INTEGER NOT NULL,
  PRIMARY KEY (decision_scene, position)
) STRICT, WITHOUT ROWID)sql",
        R"sql(CREATE TABLE loops (
  id          INTEGER PRIMARY KEY,
  query_scene INTEGER NOT NULL REFERENCES scenes(id),
  other_scene INTEGER NOT NULL REFERENCES scenes(id),
  score       REAL NOT NULL,
  inliers     INTEGER NOT NULL,
  found_time  REAL NOT NULL
) STRICT)sql",
        "CREATE INDEX loops_by_query_scene ON loops(query_scene, id)",
        R"sql(CREATE TABLE loop_pairs (
  loop_id         INTEGER NOT NULL REFERENCES loops(id),
  position        INTEGER NOT NULL,
  query_index     INTEGER NOT NULL,
  other_index     INTEGER NOT NULL,
  correspondences INTEGER NOT NULL,
  PRIMARY KEY (loop_id, position)
) STRICT, WITHOUT ROWID)sql",
        // kApplicationId, 0x506c5263 (a PRAGMA takes no bound parameter).
        "PRAGMA application_id = 1349276259",
        "PRAGMA user_version = 1",
    }};

// Version 2: the descriptors move to the descriptor file beside the
// database (descriptor_file.h), which a rebuild maps instead of copying.
// object_features.descriptor_offset is where an object's rows start in it;
// NULL for a row written at version 1, whose descriptors stay in its blob
// (read as before; nothing is moved). descriptor_file names the file (its
// id) and the end of what is committed.
const Migration kVersion2{
    2,
    "descriptor_file, object_features.descriptor_offset (descriptors in <database>-descriptors)",
    {
        "ALTER TABLE object_features ADD COLUMN descriptor_offset INTEGER "
        "CHECK (descriptor_offset IS NULL OR (descriptor_offset > 0 AND length(descriptors) = 0))",
        R"sql(CREATE TABLE descriptor_file (
  id         INTEGER PRIMARY KEY CHECK (id = 1),
  file_id    INTEGER NOT NULL CHECK (file_id > 0),
  end_offset INTEGER NOT NULL CHECK (end_offset > 0)
) STRICT)sql",
        "PRAGMA user_version = 2",
    }};

// Version 3: rehearsal (core/places/place_database.h, RehearsalOptions). A
// scene's weight counts the frames of its place (1 + those rehearsed into
// it) and last_seen is the latest one's capture time (NULL: its own). A
// rehearsed frame stores no scene: one row of rehearsals, so that a resend
// is recognised after a restart as before.
const Migration kVersion3{
    3,
    "scenes.weight, scenes.last_seen, rehearsals",
    {
        "ALTER TABLE scenes ADD COLUMN weight INTEGER NOT NULL DEFAULT 1 CHECK (weight >= 1)",
        "ALTER TABLE scenes ADD COLUMN last_seen REAL",
        R"sql(CREATE TABLE rehearsals (
  robot_id     INTEGER NOT NULL REFERENCES robots(id),
  capture_time REAL NOT NULL,
  scene_id     INTEGER NOT NULL REFERENCES scenes(id),
  receive_time REAL NOT NULL,
  overlap      REAL NOT NULL CHECK (overlap >= 0 AND overlap <= 1),
  PRIMARY KEY (robot_id, capture_time)
) STRICT, WITHOUT ROWID)sql",
        "CREATE INDEX rehearsals_by_scene ON rehearsals(scene_id)",
        "PRAGMA user_version = 3",
    }};

// Version 4: forgetting (retention, an operator's forget; store.h
// DeleteScenes). descriptor_free lists the descriptor file's extents whose
// objects were deleted, merged with their free neighbours; new descriptors
// go into the smallest extent that holds them before the file grows. The
// indexes find what a deleted scene is the far end of: loops onto it,
// assignments of its objects (promotions made by later frames), the objects
// of a landmark whose founder goes.
const Migration kVersion4{
    4,
    "descriptor_free; indexes loops(other_scene), landmark_assignments(object_scene), objects(landmark)",
    {
        R"sql(CREATE TABLE descriptor_free (
  offset INTEGER PRIMARY KEY CHECK (offset > 0 AND offset % 128 = 0),
  bytes  INTEGER NOT NULL CHECK (bytes > 0 AND bytes % 128 = 0)
) STRICT)sql",
        "CREATE INDEX descriptor_free_by_size ON descriptor_free(bytes, offset)",
        "CREATE INDEX loops_by_other_scene ON loops(other_scene)",
        "CREATE INDEX landmark_assignments_by_object ON landmark_assignments(object_scene, object_index)",
        "CREATE INDEX objects_by_landmark ON objects(landmark_scene, landmark_index) WHERE is_index = 1",
        "PRAGMA user_version = 4",
    }};

constexpr char kSqliteMagic[] = "SQLite format 3";  // and its NUL: the first 16 bytes of the file
constexpr std::size_t kHeaderBytes = 100;

// The first bytes of the file are SQLite's header; FAILED_PRECONDITION if not.
Status CheckHeader(const std::string& path, std::uintmax_t size) {
  std::array<char, kHeaderBytes> header{};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(StatusCode::kPermissionDenied, "cannot read " + path);
  in.read(header.data(), static_cast<std::streamsize>(header.size()));
  if (size < kHeaderBytes || !in || std::memcmp(header.data(), kSqliteMagic, sizeof kSqliteMagic) != 0) {
    return Status(StatusCode::kFailedPrecondition,
                  path + " is not an SQLite database (no SQLite header); refusing to open it, the file is left untouched");
  }
  return Status::Ok();
}

std::string Hex(std::int64_t value) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "0x%08llx", static_cast<unsigned long long>(value & 0xffffffffLL));
  return buffer;
}

// quick_check or integrity_check through the read-only connection; its
// first messages in the error.
Status CheckIntegrity(Connection& connection, IntegrityCheck check) {
  Result<Statement> statement = Statement::Prepare(
      connection, check == IntegrityCheck::kFull ? "PRAGMA integrity_check(10)" : "PRAGMA quick_check(10)");
  if (!statement.ok()) return statement.status();
  StatementUse use(*statement);
  std::string problems;
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    const std::string_view line = use.Text(0);
    if (line == "ok") continue;
    if (!problems.empty()) problems += "; ";
    problems += line;
  }
  if (problems.empty()) return Status::Ok();
  return Status(StatusCode::kDataLoss,
                std::string("failed ") + (check == IntegrityCheck::kFull ? "integrity_check" : "quick_check") + ": " +
                    problems);
}

// An error met while inspecting the file, said as a refusal: corrupt pages
// stay DATA_LOSS, anything else is FAILED_PRECONDITION.
Status Refused(const Status& s, const std::string& path) {
  return Status(s.code() == StatusCode::kDataLoss ? s.code() : StatusCode::kFailedPrecondition,
                path + ": " + s.message() + "; refusing to open it, the file is left untouched");
}

}  // namespace

const std::vector<Migration>& Migrations() {
  static const std::vector<Migration> migrations = {kVersion1, kVersion2, kVersion3, kVersion4};
  return migrations;
}

Result<ExistingFile> InspectFile(const std::string& path, IntegrityCheck check, int newest_version,
                                 int busy_timeout_ms) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (!fs::exists(status)) return ExistingFile{};
  if (!fs::is_regular_file(status)) {
    return Status(StatusCode::kFailedPrecondition, path + " is not a regular file");
  }
  const std::uintmax_t size = fs::file_size(path, error);
  if (error) return Status(StatusCode::kPermissionDenied, "cannot read the size of " + path + ": " + error.message());
  if (size == 0) return ExistingFile{};  // nothing in it to protect: a new database
  if (Status s = CheckHeader(path, size); !s.ok()) return s;

  Result<Connection> connection = Connection::Open(path, OpenMode::kReadOnly, busy_timeout_ms);
  if (!connection.ok()) return connection.status();
  // A read-only connection must not try to checkpoint someone's WAL on close.
  sqlite3_db_config(connection->get(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
  Result<std::int64_t> application_id = connection->QueryInt("PRAGMA application_id");
  Result<std::int64_t> version = connection->QueryInt("PRAGMA user_version");
  Result<std::int64_t> schema_objects = connection->QueryInt("SELECT count(*) FROM sqlite_schema");
  for (const Result<std::int64_t>* r : {&application_id, &version, &schema_objects}) {
    if (!r->ok()) return Refused(r->status(), path);
  }
  if (*application_id == 0 && *version == 0 && *schema_objects == 0) {
    return ExistingFile{};  // an SQLite file with nothing in it: ours to initialise
  }
  if (*application_id != kApplicationId || *version < 1) {
    return Status(StatusCode::kFailedPrecondition,
                  path + " is an SQLite database but not a placerec one (application_id " + Hex(*application_id) +
                      ", user_version " + std::to_string(*version) + ", " + std::to_string(*schema_objects) +
                      " schema objects); refusing to open it, the file is left untouched");
  }
  if (*version > newest_version) {
    return Status(StatusCode::kFailedPrecondition,
                  path + " has placerec schema version " + std::to_string(*version) +
                      ", newer than this build's " + std::to_string(newest_version) +
                      ": it was written by a newer placerec; refusing to open it, the file is left untouched");
  }
  if (Status s = CheckIntegrity(*connection, check); !s.ok()) return Refused(s, path);
  return ExistingFile{true, static_cast<int>(*version)};
}

Status Migrate(Connection& connection, std::span<const Migration> migrations) {
  if (migrations.empty()) return InternalError("no schema migrations");
  const int newest = migrations.back().version;
  Result<Transaction> transaction = Transaction::Begin(connection, TransactionKind::kImmediate);
  if (!transaction.ok()) return transaction.status();
  // Read inside the write transaction: another process cannot migrate in between.
  Result<std::int64_t> current = connection.QueryInt("PRAGMA user_version");
  if (!current.ok()) return current.status();
  if (*current > newest) {
    return Status(StatusCode::kFailedPrecondition,
                  connection.path() + " has placerec schema version " + std::to_string(*current) +
                      ", newer than this build's " + std::to_string(newest));
  }
  if (*current == newest) return Status::Ok();
  for (const Migration& step : migrations) {
    if (step.version <= *current) continue;
    for (const char* sql : step.statements) {
      if (Status s = connection.Exec(sql); !s.ok()) {
        return Status(s.code(), "schema migration to version " + std::to_string(step.version) + " failed: " +
                                    s.message());
      }
    }
    Result<std::int64_t> reached = connection.QueryInt("PRAGMA user_version");
    if (!reached.ok()) return reached.status();
    if (*reached != step.version) {
      return InternalError("schema migration " + std::to_string(step.version) + " left user_version at " +
                           std::to_string(*reached));
    }
  }
  Result<std::int64_t> application_id = connection.QueryInt("PRAGMA application_id");
  if (!application_id.ok()) return application_id.status();
  if (*application_id != kApplicationId) {
    return InternalError("schema migrations left application_id at " + Hex(*application_id));
  }
  if (Status s = transaction->Commit(); !s.ok()) return s;
  for (const Migration& step : migrations) {
    if (step.version > *current) {
      spdlog::info("storage: {}: migrated to schema version {} ({})", connection.path(), step.version, step.what);
    }
  }
  return Status::Ok();
}

}  // namespace placerec::storage
