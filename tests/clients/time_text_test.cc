#include "clients/time_text.h"

#include <gtest/gtest.h>

namespace placerec::cli {
namespace {

TEST(TimeTextTest, EpochSecondsAndIso8601AreTheSameInstant) {
  EXPECT_EQ(*ParseTimeUs("1797328800"), 1797328800000000);
  EXPECT_EQ(*ParseTimeUs("2026-12-15T10:00:00Z"), 1797328800000000);
  EXPECT_EQ(*ParseTimeUs("2026-12-15 10:00:00z"), 1797328800000000);
  EXPECT_EQ(*ParseTimeUs("2026-12-15T11:30:00+01:30"), 1797328800000000);
  EXPECT_EQ(*ParseTimeUs("2026-12-15T08:00:00-02:00"), 1797328800000000);
  EXPECT_EQ(*ParseTimeUs("1797328800.25"), 1797328800250000);
  EXPECT_EQ(*ParseTimeUs("2026-12-15T10:00:00.25Z"), 1797328800250000);
  EXPECT_EQ(*ParseTimeUs("2026-12-15T10:00:00.1234567Z"), 1797328800123456);
  EXPECT_EQ(*ParseTimeUs("1970-01-01T00:00:00Z"), 0);
  EXPECT_EQ(*ParseTimeUs("2024-02-29T00:00:00Z"), 1709164800000000);  // a leap day
}

TEST(TimeTextTest, AnythingElseIsRefusedWithTheTextInTheMessage) {
  for (const char* bad : {"", "yesterday", "12:00", "2026-12-15", "2026-12-15T10:00:00",
                          "2026-13-01T00:00:00Z", "2026-02-30T00:00:00Z", "2026-12-15T24:00:00Z",
                          "2026-12-15T10:60:00Z", "2026-12-15T10:00:00+25:00", "2026-12-15T10:00:00Zjunk",
                          "2026-12-15T10:00:00.Z", "1e400", "nan", "-5", "12abc", "1969-12-31T23:59:59Z"}) {
    const Result<std::int64_t> time = ParseTimeUs(bad);
    EXPECT_FALSE(time.ok()) << bad;
    if (!time.ok()) {
      EXPECT_EQ(time.status().code(), StatusCode::kInvalidArgument);
      EXPECT_NE(time.status().message().find(std::string("'") + bad + "'"), std::string::npos)
          << time.status().message();
    }
  }
}

TEST(TimeTextTest, FormatsUtcWithMilliseconds) {
  EXPECT_EQ(FormatTimeUs(1797328800250000), "2026-12-15T10:00:00.250Z");
  EXPECT_EQ(FormatTimeUs(1709164800000000), "2024-02-29T00:00:00.000Z");
  EXPECT_EQ(FormatTimeUs(1), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(FormatTimeUs(0), "-");
  EXPECT_EQ(*ParseTimeUs(FormatTimeUs(1797328800123000)), 1797328800123000);
}

}  // namespace
}  // namespace placerec::cli
