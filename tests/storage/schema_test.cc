// The schema and the checks at open, on real files: a new or empty file is
// migrated to the newest version; migration steps run all or nothing; a
// newer schema, a foreign SQLite file, a file that is not SQLite and a
// corrupt database are refused with a clear message, the file left byte
// for byte as it was.
#include <sqlite3.h>

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "storage/schema.h"
#include "storage/sqlite_handle.h"
#include "storage/store.h"
#include "tests/storage/store_test_support.h"

namespace placerec {
namespace {

using testing::FileBytes;
using testing::OpenStore;
using testing::OptionsAt;
using testing::TempDir;

// Raw SQLite access, as another program would have it.
class RawDatabase {
 public:
  explicit RawDatabase(const std::string& path) { EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK); }
  ~RawDatabase() { sqlite3_close(db_); }
  void Exec(const char* sql) {
    EXPECT_EQ(sqlite3_exec(db_, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sql << ": " << sqlite3_errmsg(db_);
  }
  std::string Text(const char* sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql, -1, &stmt, nullptr), SQLITE_OK) << sqlite3_errmsg(db_);
    std::string text;
    if (sqlite3_step(stmt) == SQLITE_ROW) text = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    sqlite3_finalize(stmt);
    return text;
  }

 private:
  sqlite3* db_ = nullptr;
};

int Newest() { return storage::Migrations().back().version; }

class SchemaTest : public ::testing::Test {
 protected:
  std::string path() const { return dir_.File("placerec.db"); }

  // A placerec database holding `frames` frames, closed.
  void MakeDatabase(int frames) {
    std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
    ASSERT_NE(store, nullptr);
    std::mt19937 rng(3);
    for (int id = 1; id <= frames; ++id) {
      Decision d = testing::FoundingDecision(testing::RandomScene(SceneId{id}, "r1", id * 1.0, 8, 60, rng));
      ASSERT_TRUE(store->WriteFrame(FrameRecord{std::move(d), 2.0, {}}).ok());
    }
  }

  // Opening is refused with `code` and a message saying `says`; the file is unchanged.
  void ExpectRefusedUntouched(StatusCode code, const std::string& says) {
    const std::vector<std::uint8_t> before = FileBytes(path());
    ASSERT_FALSE(before.empty());
    Result<std::unique_ptr<Store>> store = OpenSqliteStore(OptionsAt(path()));
    ASSERT_FALSE(store.ok());
    EXPECT_EQ(store.status().code(), code) << store.status().ToString();
    EXPECT_NE(store.status().message().find(says), std::string::npos) << store.status().message();
    EXPECT_NE(store.status().message().find("left untouched"), std::string::npos) << store.status().message();
    EXPECT_TRUE(FileBytes(path()) == before) << "the refused file was changed";
  }

  TempDir dir_;
};

TEST_F(SchemaTest, ANewFileIsCreatedAtTheNewestVersionInWalMode) {
  { ASSERT_NE(OpenStore(OptionsAt(path())), nullptr); }
  RawDatabase db(path());
  EXPECT_EQ(db.Text("PRAGMA user_version"), std::to_string(Newest()));
  EXPECT_EQ(db.Text("PRAGMA application_id"), std::to_string(storage::kApplicationId));
  EXPECT_EQ(db.Text("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(db.Text("PRAGMA page_size"), std::to_string(storage::kPageSize));
  for (const char* table : {"robots", "scenes", "thumbnails", "objects", "object_features", "landmark_assignments",
                            "loops", "loop_pairs"}) {
    const std::string sql = std::string("SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = '") +
                            table + "'";
    EXPECT_EQ(db.Text(sql.c_str()), "1") << table;
  }
}

TEST_F(SchemaTest, AnEmptyFileAndAnEmptySqliteDatabaseAreMigrated) {
  testing::WriteFileBytes(path(), {});
  {
    std::unique_ptr<Store> store = OpenStore(OptionsAt(path()));
    ASSERT_NE(store, nullptr);
    EXPECT_TRUE(store->Counts().ok());
  }
  EXPECT_EQ(RawDatabase(path()).Text("PRAGMA user_version"), std::to_string(Newest()));

  const std::string other = dir_.File("empty-sqlite.db");
  { RawDatabase(other).Exec("VACUUM"); }  // a valid SQLite file holding no table
  ASSERT_FALSE(FileBytes(other).empty());
  { ASSERT_NE(OpenStore(OptionsAt(other)), nullptr); }
  EXPECT_EQ(RawDatabase(other).Text("PRAGMA user_version"), std::to_string(Newest()));
}

TEST_F(SchemaTest, ANewerSchemaIsRefusedAndTheFileLeftUntouched) {
  MakeDatabase(2);
  { RawDatabase(path()).Exec("PRAGMA user_version = 99"); }  // closing checkpoints the WAL into the file
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "schema version 99, newer than this build's");
}

TEST_F(SchemaTest, AForeignSqliteDatabaseIsRefusedUntouched) {
  {
    RawDatabase db(path());
    db.Exec("CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
    db.Exec("INSERT INTO customers (name) VALUES ('ada'), ('grace')");
  }
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "not a placerec one");
}

TEST_F(SchemaTest, AForeignWalDatabaseIsRefusedUntouched) {
  {
    RawDatabase db(path());
    db.Exec("PRAGMA journal_mode = WAL");
    db.Exec("CREATE TABLE notes (body TEXT)");
    db.Exec("INSERT INTO notes VALUES ('keep me')");
  }
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "not a placerec one");
}

TEST_F(SchemaTest, AnotherApplicationsEmptyDatabaseIsRefusedUntouched) {
  { RawDatabase(path()).Exec("PRAGMA application_id = 42"); }
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "application_id 0x0000002a");
}

TEST_F(SchemaTest, AFileThatIsNotSqliteIsRefusedUntouched) {
  std::mt19937 rng(11);
  std::vector<std::uint8_t> noise(20000);
  for (std::uint8_t& b : noise) b = static_cast<std::uint8_t>(rng());
  testing::WriteFileBytes(path(), noise);
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "is not an SQLite database");
  testing::WriteFileBytes(path(), {'h', 'e', 'l', 'l', 'o', '\n'});
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "is not an SQLite database");
}

TEST_F(SchemaTest, ACorruptDatabaseIsRefusedUntouched) {
  MakeDatabase(30);
  std::vector<std::uint8_t> bytes = FileBytes(path());
  const std::size_t page = static_cast<std::size_t>(storage::kPageSize);
  const std::size_t pages = bytes.size() / page;
  ASSERT_GE(pages, 8u);
  // Three pages in the middle overwritten with noise, headers and all.
  std::mt19937 rng(5);
  for (std::size_t i = (pages / 2) * page; i < (pages / 2 + 3) * page; ++i) bytes[i] = static_cast<std::uint8_t>(rng());
  testing::WriteFileBytes(path(), bytes);
  ExpectRefusedUntouched(StatusCode::kDataLoss, "quick_check");
}

TEST_F(SchemaTest, AFolderThatDoesNotExistOrAFolderAsTheFileIsAClearError) {
  Result<std::unique_ptr<Store>> missing = OpenSqliteStore(OptionsAt(dir_.File("no-such-folder/placerec.db")));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no-such-folder/placerec.db"), std::string::npos)
      << missing.status().message();
  Result<std::unique_ptr<Store>> folder = OpenSqliteStore(OptionsAt(dir_.path().string()));
  EXPECT_EQ(folder.status().code(), StatusCode::kFailedPrecondition) << folder.status().ToString();
  EXPECT_NE(folder.status().message().find("not a regular file"), std::string::npos);
}

TEST_F(SchemaTest, MigrationStepsAboveTheFileVersionRunAllOrNothing) {
  MakeDatabase(1);
  Result<storage::Connection> connection =
      storage::Connection::Open(path(), storage::OpenMode::kReadWriteCreate, 1000);
  ASSERT_TRUE(connection.ok()) << connection.status().ToString();
  std::vector<storage::Migration> steps = storage::Migrations();
  ASSERT_EQ(Newest(), 4) << "update the step numbers of this test";
  steps.push_back(storage::Migration{5, "an extra table", {"CREATE TABLE extra (x INTEGER)", "PRAGMA user_version = 5"}});
  ASSERT_TRUE(storage::Migrate(*connection, steps).ok());
  EXPECT_EQ(*connection->QueryInt("PRAGMA user_version"), 5);
  EXPECT_EQ(*connection->QueryInt("SELECT count(*) FROM extra"), 0);
  EXPECT_EQ(*connection->QueryInt("SELECT count(*) FROM scenes"), 1);  // versions 1 to 4 did not run again

  // Two more steps, the second failing: neither is applied.
  steps.push_back(storage::Migration{6, "fine", {"CREATE TABLE extra6 (x INTEGER)", "PRAGMA user_version = 6"}});
  steps.push_back(storage::Migration{7, "fails", {"CREATE TABLE extra (x INTEGER)", "PRAGMA user_version = 7"}});
  const Status failed = storage::Migrate(*connection, steps);
  EXPECT_FALSE(failed.ok());
  EXPECT_NE(failed.message().find("migration to version 7 failed"), std::string::npos) << failed.message();
  EXPECT_EQ(*connection->QueryInt("PRAGMA user_version"), 5);
  EXPECT_FALSE(connection->QueryInt("SELECT count(*) FROM extra6").ok());

  // A step that forgets its user_version is caught.
  steps.resize(6);
  steps.push_back(storage::Migration{7, "no version", {"CREATE TABLE extra7 (x INTEGER)"}});
  EXPECT_EQ(storage::Migrate(*connection, steps).code(), StatusCode::kInternal);

  // A build whose newest step is below the file's version refuses it.
  steps.resize(4);
  EXPECT_EQ(storage::Migrate(*connection, steps).code(), StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace placerec
