// The SIFT-database baseline of Fig. 6 on the shared Strecha photos, and its
// contract on bad input.
#include "core/places/sift_database.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/test_data.h"

namespace placerec {
namespace {

const RobotId kRobot{"r1"};

// SIFT descriptors (CV_32F) of one photo; cached because SIFT is the slow
// part and several tests read the same frames.
const cv::Mat& Descriptors(const std::string& set, int frame) {
  static std::map<std::pair<std::string, int>, cv::Mat> cache;
  auto it = cache.find({set, frame});
  if (it != cache.end()) return it->second;
  const std::vector<std::string> paths = testing::StrechaImages("strecha-768/" + set);
  cv::Mat descriptors;
  if (frame < static_cast<int>(paths.size())) {
    const cv::Mat gray = cv::imdecode(testing::ReadFileBytes(paths[static_cast<std::size_t>(frame)]),
                                      cv::IMREAD_GRAYSCALE);
    std::vector<cv::KeyPoint> keypoints;
    if (!gray.empty()) cv::SIFT::create()->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  }
  return cache.emplace(std::make_pair(set, frame), descriptors).first->second;
}

const cv::Mat& Castle(int frame) { return Descriptors("castle-P30", frame); }

// Castle frames first..last as scenes frame+1, robot r1, t = 10 s * frame,
// the timing of castle-P30/sequence.txt.
void AddCastleFrames(SiftDatabase& db, int first, int last) {
  for (int i = first; i <= last; ++i) {
    ASSERT_FALSE(Castle(i).empty()) << "castle frame " << i;
    ASSERT_TRUE(db.Add(SceneId{i + 1}, kRobot, 10.0 * i, Castle(i)).ok()) << "castle frame " << i;
  }
}

std::string Describe(const std::vector<Loop>& loops) {
  std::string out;
  for (const Loop& l : loops) {
    out += " scene " + std::to_string(l.scene.value) + " (t " + std::to_string(l.capture_time) +
           ", score " + std::to_string(l.score) + ")";
  }
  return out.empty() ? " none" : out;
}

class SiftDatabaseOnCastle : public ::testing::Test {
 protected:
  void SetUp() override {
    PLACEREC_REQUIRE_DATA();
    ASSERT_EQ(testing::StrechaImages("strecha-768/castle-P30").size(), 30u);
    AddCastleFrames(db_, 0, 9);
  }
  SiftDatabase db_{SiftDatabaseOptions{}};
};

TEST_F(SiftDatabaseOnCastle, StoresEveryDescriptorOfEveryFrame) {
  std::size_t rows = 0;
  for (int i = 0; i <= 9; ++i) rows += static_cast<std::size_t>(Castle(i).rows);
  EXPECT_EQ(db_.scenes(), 10u);
  EXPECT_EQ(db_.descriptors(), rows);
  // At least the float matrix itself.
  EXPECT_GE(db_.memory_bytes(), rows * 128 * sizeof(float));
}

TEST_F(SiftDatabaseOnCastle, AStoredFrameFindsItselfFirst) {
  Result<std::vector<Loop>> loops = db_.Query(Castle(1), 10);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  ASSERT_FALSE(loops->empty());
  const Loop& best = loops->front();
  EXPECT_EQ(best.scene, SceneId{2}) << Describe(*loops);
  EXPECT_GT(best.score, 0.9) << Describe(*loops);
  EXPECT_EQ(best.robot, kRobot);
  EXPECT_DOUBLE_EQ(best.capture_time, 10.0);
  EXPECT_TRUE(best.pairs.empty());
  EXPECT_EQ(best.inliers, -1);
  for (std::size_t i = 1; i < loops->size(); ++i) {
    EXPECT_GE((*loops)[i - 1].score, (*loops)[i].score) << "not ranked best first";
  }
}

TEST_F(SiftDatabaseOnCastle, TheLastFrameClosesTheLoopOnTheFirstFrames) {
  // castle-P30 README: 0029 revisits 0001-0006 (scenes 2..7).
  Result<std::vector<Loop>> loops = db_.Decide(Castle(29), kRobot, 290.0);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  ASSERT_FALSE(loops->empty()) << "no loop for frame 29";
  EXPECT_GE(loops->front().scene.value, 2) << Describe(*loops);
  EXPECT_LE(loops->front().scene.value, 7) << Describe(*loops);
  std::printf("frame 29 against frames 0-9:%s\n", Describe(*loops).c_str());
}

TEST_F(SiftDatabaseOnCastle, DecideLeavesOutRecentFramesOfTheSameRobot) {
  // Without a gap, frame 10 matches its neighbours 5..9 (t 50..90) ...
  Result<std::vector<Loop>> all = db_.Query(Castle(10), 10);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  bool recent_seen = false;
  for (const Loop& l : *all) recent_seen |= std::abs(l.capture_time - 100.0) < 60.0;
  ASSERT_TRUE(recent_seen) << "the exclusion below would test nothing:" << Describe(*all);
  std::printf("frame 10, no gap:%s\n", Describe(*all).c_str());
  // ... and Decide with the default 60 s gap must drop every one of them.
  Result<std::vector<Loop>> loops = db_.Decide(Castle(10), kRobot, 100.0);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  for (const Loop& l : *loops) {
    EXPECT_GE(std::abs(l.capture_time - 100.0), 60.0) << Describe(*loops);
  }
  std::printf("frame 10 at t=100, gap 60:%s\n", Describe(*loops).c_str());
}

TEST_F(SiftDatabaseOnCastle, AnotherRobotIsNotSubjectToTheGap) {
  Result<std::vector<Loop>> loops = db_.Decide(Castle(9), RobotId{"r2"}, 90.0);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  ASSERT_FALSE(loops->empty());
  EXPECT_EQ(loops->front().scene, SceneId{10}) << Describe(*loops);
}

TEST_F(SiftDatabaseOnCastle, ADifferentPlaceGivesNoLoop) {
  const cv::Mat& church = Descriptors("Herz-Jesus-P25", 0);
  ASSERT_FALSE(church.empty());
  Result<std::vector<Loop>> loops = db_.Decide(church, RobotId{"r2"}, 1000.0);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  EXPECT_TRUE(loops->empty()) << Describe(*loops);
  // The read-only query with the thresholds at their floor shows how close
  // chance matches come to them.
  SiftDatabaseOptions floor;
  floor.min_matches = 1;
  floor.min_matched_fraction = 0.0;
  SiftDatabase loose(floor);
  AddCastleFrames(loose, 0, 9);
  Result<std::vector<Loop>> chance = loose.Query(church, 1);
  ASSERT_TRUE(chance.ok());
  std::printf("Herz-Jesus 0000 against castle 0-9, best chance score:%s\n", Describe(*chance).c_str());
}

TEST_F(SiftDatabaseOnCastle, AddAfterAQueryIsSeenByTheNextQuery) {
  ASSERT_TRUE(db_.Query(Castle(1), 1).ok());  // builds the index
  ASSERT_TRUE(db_.Add(SceneId{30}, kRobot, 290.0, Castle(29)).ok());
  Result<std::vector<Loop>> loops = db_.Query(Castle(29), 1);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  ASSERT_EQ(loops->size(), 1u);
  EXPECT_EQ(loops->front().scene, SceneId{30});
  EXPECT_GT(loops->front().score, 0.9);
}

TEST_F(SiftDatabaseOnCastle, ByteDescriptorsMatchLikeFloatOnes) {
  cv::Mat bytes;
  Castle(1).convertTo(bytes, CV_8U);  // OpenCV's SIFT floats are integers 0..255
  Result<std::vector<Loop>> loops = db_.Query(bytes, 1);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  ASSERT_EQ(loops->size(), 1u);
  EXPECT_EQ(loops->front().scene, SceneId{2});
  EXPECT_GT(loops->front().score, 0.9);
}

TEST_F(SiftDatabaseOnCastle, MaxResultsCapsTheRanking) {
  Result<std::vector<Loop>> loops = db_.Query(Castle(5), 2);
  ASSERT_TRUE(loops.ok());
  EXPECT_LE(loops->size(), 2u);
  EXPECT_EQ(db_.Query(Castle(5), 0).status().code(), StatusCode::kInvalidArgument);
}

// Timing for the summary, not a pass criterion: the machine is shared.
TEST(SiftDatabaseTiming, OneFrameAgainstThirtyStoredFrames) {
  PLACEREC_REQUIRE_DATA();
  SiftDatabase db(SiftDatabaseOptions{});
  AddCastleFrames(db, 0, 29);
  const cv::Mat query = Descriptors("Herz-Jesus-P25", 5);  // unmatched: the slow case of Fig. 6
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  ASSERT_TRUE(db.Query(Castle(15), 10).ok());  // first query builds the index
  const auto t1 = Clock::now();
  ASSERT_TRUE(db.Query(Castle(15), 10).ok());
  const auto t2 = Clock::now();
  ASSERT_TRUE(db.Query(query, 10).ok());
  const auto t3 = Clock::now();
  auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::printf("%zu stored descriptors, %.1f MB: build+query %.1f ms; matched query (%d rows) %.1f ms; "
              "unmatched query (%d rows) %.1f ms\n",
              db.descriptors(), db.memory_bytes() / 1e6, ms(t1 - t0), Castle(15).rows, ms(t2 - t1),
              query.rows, ms(t3 - t2));
}

TEST(SiftDatabase, AnEmptyDatabaseFindsNothing) {
  SiftDatabase db(SiftDatabaseOptions{});
  cv::Mat query(50, 128, CV_32F, cv::Scalar(1.0f));
  Result<std::vector<Loop>> loops = db.Decide(query, kRobot, 0.0);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  EXPECT_TRUE(loops->empty());
  EXPECT_EQ(db.scenes(), 0u);
  EXPECT_EQ(db.descriptors(), 0u);
}

TEST(SiftDatabase, AnEmptyQueryFindsNothing) {
  SiftDatabase db(SiftDatabaseOptions{});
  cv::Mat stored(50, 128, CV_32F);
  cv::randu(stored, 0.0, 255.0);
  ASSERT_TRUE(db.Add(SceneId{1}, kRobot, 0.0, stored).ok());
  Result<std::vector<Loop>> loops = db.Query(cv::Mat(), 5);
  ASSERT_TRUE(loops.ok()) << loops.status().ToString();
  EXPECT_TRUE(loops->empty());
}

TEST(SiftDatabase, AFrameWithoutKeypointsIsStoredButNeverMatches) {
  SiftDatabase db(SiftDatabaseOptions{});
  EXPECT_TRUE(db.Add(SceneId{1}, kRobot, 0.0, cv::Mat()).ok());
  EXPECT_EQ(db.scenes(), 1u);
  EXPECT_EQ(db.descriptors(), 0u);
}

TEST(SiftDatabase, BadInputIsInvalidArgumentAndChangesNothing) {
  SiftDatabase db(SiftDatabaseOptions{});
  const cv::Mat good(30, 128, CV_32F, cv::Scalar(2.0f));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  cv::Mat poisoned = good.clone();
  poisoned.at<float>(3, 7) = std::numeric_limits<float>::quiet_NaN();
  const std::vector<std::pair<const char*, Status>> adds = {
      {"64 columns", db.Add(SceneId{1}, kRobot, 0.0, cv::Mat(30, 64, CV_32F, cv::Scalar(0)))},
      {"CV_64F", db.Add(SceneId{1}, kRobot, 0.0, cv::Mat(30, 128, CV_64F, cv::Scalar(0)))},
      {"two channels", db.Add(SceneId{1}, kRobot, 0.0, cv::Mat(30, 128, CV_8UC2, cv::Scalar(0)))},
      {"NaN descriptor", db.Add(SceneId{1}, kRobot, 0.0, poisoned)},
      {"NaN time", db.Add(SceneId{1}, kRobot, nan, good)},
      {"infinite time", db.Add(SceneId{1}, kRobot, inf, good)},
      {"empty robot", db.Add(SceneId{1}, RobotId{""}, 0.0, good)},
      {"scene id 0", db.Add(SceneId{0}, kRobot, 0.0, good)},
  };
  for (const auto& [what, status] : adds) {
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << what << ": " << status.ToString();
    EXPECT_FALSE(status.message().empty()) << what;
  }
  EXPECT_EQ(db.scenes(), 0u);
  EXPECT_EQ(db.descriptors(), 0u);

  EXPECT_EQ(db.Decide(good, RobotId{""}, 0.0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(db.Decide(good, kRobot, nan).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(db.Decide(cv::Mat(5, 127, CV_32F, cv::Scalar(0)), kRobot, 0.0).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(db.Query(cv::Mat(5, 128, CV_16U, cv::Scalar(0)), 3).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(SiftDatabase, TheSameSceneTwiceIsRefused) {
  SiftDatabase db(SiftDatabaseOptions{});
  const cv::Mat d(10, 128, CV_8U, cv::Scalar(3));
  ASSERT_TRUE(db.Add(SceneId{1}, kRobot, 0.0, d).ok());
  EXPECT_EQ(db.Add(SceneId{1}, kRobot, 5.0, d).code(), StatusCode::kAlreadyExists);
  EXPECT_EQ(db.scenes(), 1u);
  EXPECT_EQ(db.descriptors(), 10u);
}

TEST(SiftDatabaseOptions, ValidateChecksEveryField) {
  EXPECT_TRUE(SiftDatabaseOptions{}.Validate().ok());
  auto invalid = [](auto change) {
    SiftDatabaseOptions o;
    change(o);
    return o.Validate().code() == StatusCode::kInvalidArgument;
  };
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.ratio = 0.0; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.ratio = 1.01; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.ratio = std::nan(""); }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.kd_trees = 0; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.checks = 0; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.min_matched_fraction = -0.1; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.min_matched_fraction = 1.5; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.min_matches = 0; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.min_time_gap_s = -1.0; }));
  EXPECT_TRUE(invalid([](SiftDatabaseOptions& o) { o.max_results = 0; }));
  SiftDatabaseOptions edge;
  edge.ratio = 1.0;
  edge.min_matched_fraction = 0.0;
  edge.min_time_gap_s = 0.0;
  EXPECT_TRUE(edge.Validate().ok());
  // A database built with bad options refuses work instead of guessing.
  SiftDatabaseOptions bad;
  bad.kd_trees = 0;
  SiftDatabase db(bad);
  EXPECT_EQ(db.Add(SceneId{1}, kRobot, 0.0, cv::Mat()).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace placerec
