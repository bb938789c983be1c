#include "clients/load/load_tally.h"

#include <gtest/gtest.h>

namespace placerec::cli::load {
namespace {

TEST(LoadTallyTest, NearestRankPercentiles) {
  std::vector<double> samples;
  for (int i = 100; i >= 1; --i) samples.push_back(i);  // 1..100 ms, unsorted
  const LatencySummary s = Summarize(samples);
  EXPECT_EQ(s.p50, 50);
  EXPECT_EQ(s.p95, 95);
  EXPECT_EQ(s.p99, 99);
  EXPECT_EQ(s.max, 100);
  const LatencySummary one = Summarize({7.5});
  EXPECT_EQ(one.p50, 7.5);
  EXPECT_EQ(one.p99, 7.5);
  const LatencySummary none = Summarize({});
  EXPECT_EQ(none.max, 0);
}

TEST(LoadTallyTest, MergeAddsEveryCount) {
  RobotTally a, b;
  a.due = 5, a.sent = 4, a.accepted = 3, a.dropped_flow_control = 1, a.unanswered = 1;
  a.answers = {{"OK", 3}};
  a.latency_ms = {1, 2, 3};
  b.due = 2, b.sent = 2, b.accepted = 1, b.dropped_busy = 0;
  b.answers = {{"OK", 1}, {"RESOURCE_EXHAUSTED", 1}};
  b.stream_errors = {{"UNAVAILABLE", 1}};
  b.latency_ms = {4};
  a.Merge(b);
  EXPECT_EQ(a.due, 7);
  EXPECT_EQ(a.sent, 6);
  EXPECT_EQ(a.accepted, 4);
  EXPECT_EQ(a.answered(), 5);
  EXPECT_EQ(a.dropped(), 1);
  EXPECT_EQ(a.answers.at("OK"), 4);
  EXPECT_EQ(a.answers.at("RESOURCE_EXHAUSTED"), 1);
  EXPECT_EQ(a.stream_errors.at("UNAVAILABLE"), 1);
  EXPECT_EQ(a.latency_ms.size(), 4u);
}

}  // namespace
}  // namespace placerec::cli::load
