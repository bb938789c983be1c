// Which map a call names and where a map's files are (server/maps.h),
// without a server.
#include "server/maps.h"

#include <gtest/gtest.h>

namespace placerec::server {
namespace {

CallMetadata WithMap(std::initializer_list<const char*> values) {
  CallMetadata metadata;
  metadata.emplace("authorization", "Bearer t");
  for (const char* value : values) metadata.emplace(kMapMetadataKey, value);
  return metadata;
}

TEST(MapNameTest, DnsLabelsAreMapNames) {
  for (const std::string& name : {std::string("a"), std::string("default"), std::string("site-3"), std::string("0"),
                                  std::string(63, 'x')}) {
    EXPECT_TRUE(ValidateMapName(name).ok()) << name;
  }
}

TEST(MapNameTest, OtherNamesAreRefusedWithTheReason) {
  for (const std::string& name : {std::string(), std::string("A"), std::string("-a"), std::string("a-"),
                                 std::string("a_b"), std::string("a.b"), std::string("a b"), std::string("../x"),
                                 std::string(64, 'x')}) {
    const Status s = ValidateMapName(name);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << name;
    EXPECT_NE(s.message().find("[a-z0-9-]"), std::string::npos) << s.message();
  }
}

TEST(MapDatabasePathTest, TheDefaultMapKeepsTheDatabaseFile) {
  EXPECT_EQ(MapDatabasePath("placerec.db", "default"), "placerec.db");
  EXPECT_EQ(MapDatabasePath("/var/lib/placerec/placerec.db", "default"), "/var/lib/placerec/placerec.db");
}

TEST(MapDatabasePathTest, AnotherMapsFileIsBesideIt) {
  EXPECT_EQ(MapDatabasePath("placerec.db", "a"), "placerec-a.db");
  EXPECT_EQ(MapDatabasePath("/var/lib/placerec/placerec.db", "site-3"), "/var/lib/placerec/placerec-site-3.db");
  EXPECT_EQ(MapDatabasePath("/data/maps", "b"), "/data/maps-b");
}

TEST(RequestedMapTest, NeitherMetadataNorFieldIsTheDefaultMap) {
  EXPECT_EQ(*RequestedMap(WithMap({}), ""), "default");
}

TEST(RequestedMapTest, EitherAloneOrBothAgreeing) {
  EXPECT_EQ(*RequestedMap(WithMap({"a"}), ""), "a");
  EXPECT_EQ(*RequestedMap(WithMap({}), "b"), "b");
  EXPECT_EQ(*RequestedMap(WithMap({"c"}), "c"), "c");
  EXPECT_EQ(*RequestedMap(WithMap({"c", "c"}), ""), "c");
}

TEST(RequestedMapTest, ConflictsAreRefusedNamingBoth) {
  const Result<std::string> field = RequestedMap(WithMap({"a"}), "b");
  ASSERT_EQ(field.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(field.status().message().find("names map a, the request's map_id b"), std::string::npos)
      << field.status().message();
  const Result<std::string> twice = RequestedMap(WithMap({"a", "b"}), "");
  ASSERT_EQ(twice.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(twice.status().message().find("two maps: a and b"), std::string::npos) << twice.status().message();
}

TEST(RequestedMapTest, ANameThatIsNoMapNameIsRefused) {
  EXPECT_EQ(RequestedMap(WithMap({"A"}), "").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RequestedMap(WithMap({}), "../etc").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace placerec::server
