#include "server/token_bucket.h"

#include <gtest/gtest.h>

namespace placerec::server {
namespace {

using std::chrono::milliseconds;

TEST(TokenBucketTest, StartsFullThenRefusesUntilRefilled) {
  const TokenBucket::Clock::time_point t0{};
  TokenBucket bucket(10.0, 3.0, t0);  // 10 a second, at most 3
  EXPECT_TRUE(bucket.Take(t0));
  EXPECT_TRUE(bucket.Take(t0));
  EXPECT_TRUE(bucket.Take(t0));
  EXPECT_FALSE(bucket.Take(t0)) << "the burst is spent";
  EXPECT_FALSE(bucket.Take(t0 + milliseconds(99))) << "0.99 of a token";
  EXPECT_TRUE(bucket.Take(t0 + milliseconds(101)));
  EXPECT_FALSE(bucket.Take(t0 + milliseconds(101)));
}

TEST(TokenBucketTest, NeverHoldsMoreThanTheBurst) {
  const TokenBucket::Clock::time_point t0{};
  TokenBucket bucket(10.0, 2.0, t0);
  const auto later = t0 + std::chrono::hours(1);
  EXPECT_TRUE(bucket.Take(later));
  EXPECT_TRUE(bucket.Take(later));
  EXPECT_FALSE(bucket.Take(later));
}

TEST(TokenBucketTest, ARefusalTakesNothing) {
  const TokenBucket::Clock::time_point t0{};
  TokenBucket bucket(1.0, 1.0, t0);
  EXPECT_TRUE(bucket.Take(t0));
  for (int i = 1; i < 10; ++i) EXPECT_FALSE(bucket.Take(t0 + milliseconds(i * 99)));
  EXPECT_TRUE(bucket.Take(t0 + milliseconds(1000)));
}

}  // namespace
}  // namespace placerec::server
