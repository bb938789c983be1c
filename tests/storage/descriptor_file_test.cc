// The descriptor file beside the database (storage/descriptor_file.h), on
// real files: the descriptors live there and nowhere else, a rebuild's
// decisions point into its mapping, a tail no commit owns is cut at open, a
// missing, short or foreign file is refused with the files left as they
// were, and a database of schema version 1 (descriptors in its blobs)
// migrates and reads back, old rows and new.
#include <sqlite3.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/place_database.h"
#include "storage/descriptor_file.h"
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

constexpr int kObjects = 6;
constexpr int kRowsPerObject = 40;

std::int64_t Size(const std::string& path) { return static_cast<std::int64_t>(std::filesystem::file_size(path)); }

std::int64_t DescriptorBytes(const std::vector<Decision>& decisions) {
  std::int64_t bytes = 0;
  for (const Decision& d : decisions) {
    for (const StoredObject& o : d.scene.objects) bytes += static_cast<std::int64_t>(o.descriptors.total());
  }
  return bytes;
}

class DescriptorFileTest : public ::testing::Test {
 protected:
  std::string db() const { return dir_.File("placerec.db"); }
  std::string descriptors() const { return storage::DescriptorFilePath(db()); }

  Decision Frame(int id) {
    return testing::FoundingDecision(testing::RandomScene(SceneId{id}, "r1", id * 10.0, kObjects, kRowsPerObject, rng_));
  }

  // Writes frames first..last into the store at `path`, closes it, returns them.
  std::vector<Decision> Write(const std::string& path, int first, int last) {
    std::vector<Decision> written;
    std::unique_ptr<Store> store = OpenStore(OptionsAt(path));
    if (store == nullptr) return written;
    for (int id = first; id <= last; ++id) {
      Decision d = Frame(id);
      const Result<FrameWritten> r = store->WriteFrame(FrameRecord{d, 1.0, {}});
      EXPECT_TRUE(r.ok()) << r.status().ToString();
      written.push_back(std::move(d));
    }
    return written;
  }

  void ExpectStored(const std::vector<Decision>& expected) {
    std::unique_ptr<Store> store = OpenStore(OptionsAt(db()));
    ASSERT_NE(store, nullptr);
    const std::vector<Decision> read = testing::ReadAll(*store);
    ASSERT_EQ(read.size(), expected.size());
    for (std::size_t i = 0; i < read.size(); ++i) testing::ExpectSameDecision(expected[i], read[i]);
  }

  // Opening is refused with `code` and a message saying `says`; neither file changes.
  void ExpectRefusedUntouched(StatusCode code, const std::string& says) {
    const std::vector<std::uint8_t> database_before = FileBytes(db());
    const std::vector<std::uint8_t> descriptors_before = FileBytes(descriptors());
    Result<std::unique_ptr<Store>> store = OpenSqliteStore(OptionsAt(db()));
    ASSERT_FALSE(store.ok());
    EXPECT_EQ(store.status().code(), code) << store.status().ToString();
    EXPECT_NE(store.status().message().find(says), std::string::npos) << store.status().message();
    EXPECT_NE(store.status().message().find("left untouched"), std::string::npos) << store.status().message();
    EXPECT_TRUE(FileBytes(db()) == database_before) << "the database was changed";
    EXPECT_TRUE(FileBytes(descriptors()) == descriptors_before) << "the descriptor file was changed";
  }

  TempDir dir_;
  std::mt19937 rng_{29};
};

TEST_F(DescriptorFileTest, TheDescriptorsLiveInTheFileAndARebuildPointsIntoItsMapping) {
  const std::vector<Decision> written = Write(db(), 1, 5);
  EXPECT_EQ(Size(descriptors()), storage::kDescriptorFileHeaderBytes + DescriptorBytes(written));
  {
    Result<storage::Connection> raw = storage::Connection::Open(db(), storage::OpenMode::kReadOnly, 1000);
    ASSERT_TRUE(raw.ok()) << raw.status().ToString();
    EXPECT_EQ(*raw->QueryInt("SELECT sum(length(descriptors)) FROM object_features"), 0);
    EXPECT_EQ(*raw->QueryInt("SELECT count(*) FROM object_features WHERE descriptor_offset IS NULL"), 0);
    EXPECT_EQ(*raw->QueryInt("SELECT end_offset FROM descriptor_file"), Size(descriptors()));
  }
  ExpectStored(written);

  std::unique_ptr<Store> store = OpenStore(OptionsAt(db()));
  ASSERT_NE(store, nullptr);
  ExternalDescriptorMemory mapped;
  std::vector<Decision> views;
  const Status s = store->ForEachDecision(
      [&](Decision&& d) {
        views.push_back(std::move(d));
        return Status::Ok();
      },
      [&](ExternalDescriptorMemory m) { mapped = std::move(m); });
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_NE(mapped.owner, nullptr);
  EXPECT_EQ(mapped.bytes, static_cast<std::size_t>(Size(descriptors())));
  ASSERT_EQ(views.size(), written.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    testing::ExpectSameDecision(written[i], views[i]);
    for (const StoredObject& o : views[i].scene.objects) {
      EXPECT_GE(o.descriptors.data, mapped.data);
      EXPECT_LE(o.descriptors.data + o.descriptors.total(), mapped.data + mapped.bytes);
    }
  }
}

TEST_F(DescriptorFileTest, BytesNoCommitOwnsAreCutAtOpenAndWritingGoesOn) {
  std::vector<Decision> written = Write(db(), 1, 3);
  const std::int64_t committed = Size(descriptors());
  std::vector<std::uint8_t> bytes = FileBytes(descriptors());
  bytes.resize(bytes.size() + 5000, 0xab);  // what a crash between the append and the commit leaves
  testing::WriteFileBytes(descriptors(), bytes);
  const std::vector<Decision> more = Write(db(), 4, 6);
  written.insert(written.end(), more.begin(), more.end());
  EXPECT_EQ(Size(descriptors()), committed + DescriptorBytes(more));
  ExpectStored(written);
}

TEST_F(DescriptorFileTest, AMissingFileIsRefusedAsDataLoss) {
  Write(db(), 1, 2);
  std::filesystem::remove(descriptors());
  const std::vector<std::uint8_t> before = FileBytes(db());
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(OptionsAt(db()));
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kDataLoss) << store.status().ToString();
  EXPECT_NE(store.status().message().find("is missing"), std::string::npos) << store.status().message();
  EXPECT_TRUE(FileBytes(db()) == before);
  EXPECT_FALSE(std::filesystem::exists(descriptors())) << "a missing file must not be made up";
}

TEST_F(DescriptorFileTest, AShorterFileIsRefusedAsDataLoss) {
  Write(db(), 1, 2);
  std::vector<std::uint8_t> bytes = FileBytes(descriptors());
  bytes.resize(bytes.size() - 128);
  testing::WriteFileBytes(descriptors(), bytes);
  ExpectRefusedUntouched(StatusCode::kDataLoss, "fewer than");
}

TEST_F(DescriptorFileTest, AnotherDatabasesFileIsRefused) {
  Write(db(), 1, 2);
  const std::string other = dir_.File("other.db");
  Write(other, 1, 2);
  std::filesystem::copy_file(storage::DescriptorFilePath(other), descriptors(),
                             std::filesystem::copy_options::overwrite_existing);
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "belongs to another database");

  testing::WriteFileBytes(descriptors(), std::vector<std::uint8_t>(4096, 0x11));
  ExpectRefusedUntouched(StatusCode::kFailedPrecondition, "not a placerec descriptor file");
}

TEST_F(DescriptorFileTest, ANewDatabaseTakesOverAnEmptyLeftoverFileButNotOneWithRows) {
  const std::string other = dir_.File("other.db");
  Write(other, 1, 2);
  std::filesystem::copy_file(storage::DescriptorFilePath(other), descriptors());
  const std::vector<std::uint8_t> before = FileBytes(descriptors());
  Result<std::unique_ptr<Store>> refused = OpenSqliteStore(OptionsAt(db()));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition) << refused.status().ToString();
  EXPECT_NE(refused.status().message().find("names no descriptor file"), std::string::npos)
      << refused.status().message();
  EXPECT_TRUE(FileBytes(descriptors()) == before);
  EXPECT_FALSE(std::filesystem::exists(db())) << "nothing is created beside a refused file";

  // A header alone: what a create leaves when its database row never committed.
  std::vector<std::uint8_t> header(before.begin(), before.begin() + storage::kDescriptorFileHeaderBytes);
  testing::WriteFileBytes(descriptors(), header);
  const std::vector<Decision> written = Write(db(), 1, 2);
  ExpectStored(written);
}

TEST_F(DescriptorFileTest, ASecondStoreOnTheSameDatabaseIsRefusedWhileTheFirstIsOpen) {
  std::vector<Decision> written = Write(db(), 1, 2);
  {
    std::unique_ptr<Store> first = OpenStore(OptionsAt(db()));
    ASSERT_NE(first, nullptr);
    Result<std::unique_ptr<Store>> second = OpenSqliteStore(OptionsAt(db()));
    ASSERT_FALSE(second.ok());
    EXPECT_EQ(second.status().code(), StatusCode::kFailedPrecondition) << second.status().ToString();
    EXPECT_NE(second.status().message().find("another process"), std::string::npos) << second.status().message();
    Decision d = Frame(3);
    ASSERT_TRUE(first->WriteFrame(FrameRecord{d, 1.0, {}}).ok());  // the first goes on undisturbed
    written.push_back(std::move(d));
  }
  ExpectStored(written);  // and once it is closed, the database opens again
}

// A version 1 database as an earlier placerec wrote it, descriptors in the blob.
void WriteVersion1Database(const std::string& path, const Decision& d) {
  {
    Result<storage::Connection> c = storage::Connection::Open(path, storage::OpenMode::kReadWriteCreate, 1000);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE(storage::Migrate(*c, std::span(storage::Migrations()).first(1)).ok());
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
  const auto exec = [&](const std::string& sql) {
    EXPECT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sql << sqlite3_errmsg(raw);
  };
  const StoredScene& scene = d.scene;
  int stored = 0;
  for (const StoredObject& o : scene.objects) stored += o.descriptors.rows;
  exec("INSERT INTO robots(id, name) VALUES (1, '" + scene.robot.value + "')");
  exec("INSERT INTO scenes VALUES (" + std::to_string(scene.id.value) + ", 1, " + std::to_string(scene.capture_time) +
       ", 1.0, " + std::to_string(scene.image_size.width) + ", " + std::to_string(scene.image_size.height) + ", " +
       std::to_string(scene.sift_total) + ", " + std::to_string(scene.objects.size()) + ", " + std::to_string(stored) +
       ")");
  sqlite3_stmt* features = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "INSERT INTO object_features VALUES (?1, ?2, ?3)", -1, &features, nullptr),
            SQLITE_OK);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const StoredObject& o = scene.objects[i];
    const std::int64_t row = storage::ObjectRowId(ObjectKey{scene.id, static_cast<int>(i)});
    exec("INSERT INTO objects VALUES (" + std::to_string(row) + ", " + std::to_string(scene.id.value) + ", " +
         std::to_string(i) + ", " + std::to_string(o.descriptors.rows) + ", " + std::to_string(o.bbox.x) + ", " +
         std::to_string(o.bbox.y) + ", " + std::to_string(o.bbox.width) + ", " + std::to_string(o.bbox.height) +
         ", " + std::to_string(o.area) + ", " + std::to_string(o.saliency) + ", 0, NULL, NULL)");
    sqlite3_bind_int64(features, 1, row);
    sqlite3_bind_blob(features, 2, o.descriptors.data, static_cast<int>(o.descriptors.total()), SQLITE_STATIC);
    sqlite3_bind_blob(features, 3, o.keypoints.data(), static_cast<int>(o.keypoints.size() * sizeof(cv::Point2f)),
                      SQLITE_STATIC);
    EXPECT_EQ(sqlite3_step(features), SQLITE_DONE) << sqlite3_errmsg(raw);
    sqlite3_reset(features);
  }
  sqlite3_finalize(features);
  sqlite3_close(raw);
}

TEST_F(DescriptorFileTest, AVersion1DatabaseMigratesAndItsBlobsReadBackBesideNewRows) {
  Decision old = testing::PlainDecision(testing::RandomScene(SceneId{1}, "r1", 1.0, kObjects, kRowsPerObject, rng_));
  for (StoredObject& o : old.scene.objects) {  // values a text round trip keeps exactly
    o.area = 100.0;
    o.saliency = 0.5;
  }
  WriteVersion1Database(db(), old);
  ASSERT_FALSE(std::filesystem::exists(descriptors()));
  std::vector<Decision> written{old};
  const std::vector<Decision> more = Write(db(), 2, 3);
  ASSERT_EQ(more.size(), 2u);
  written.insert(written.end(), more.begin(), more.end());
  ExpectStored(written);
  {
    Result<storage::Connection> raw = storage::Connection::Open(db(), storage::OpenMode::kReadOnly, 1000);
    ASSERT_TRUE(raw.ok());
    EXPECT_EQ(*raw->QueryInt("PRAGMA user_version"), 4);
    EXPECT_EQ(*raw->QueryInt("SELECT count(*) FROM object_features WHERE descriptor_offset IS NULL"), kObjects);
  }

  // The rebuild copies the old rows' descriptors and leaves the new ones in the mapping.
  std::unique_ptr<Store> store = OpenStore(OptionsAt(db()));
  ASSERT_NE(store, nullptr);
  PlaceDatabase database{PlaceDatabaseOptions{}};
  Result<RebuildReport> rebuilt = RebuildIndex(*store, database);
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().ToString();
  EXPECT_EQ(rebuilt->scenes, 3);
  for (const Decision& d : written) {
    const std::optional<StoredScene> scene = database.GetScene(d.scene.id);
    ASSERT_TRUE(scene.has_value());
    testing::ExpectSameScene(d.scene, *scene);
  }
}

}  // namespace
}  // namespace placerec
