// The exact integer nearest-neighbour search and the object matcher built on
// it: the neighbours equal a brute-force scan (every kernel, ties included);
// the ratio test, the distance cut, the mutual check and the thresholds do
// what their options say; empty and one-row inputs; scene matching equals
// the old BFMatcher-based matcher (tests/core/places/object_matcher_reference.h) on
// synthetic scenes. Real descriptors: object_matcher_data_test.cc.
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/descriptor_distance.h"
#include "core/places/object_matcher.h"
#include "tests/core/places/object_matcher_reference.h"

namespace placerec {
namespace {

cv::Mat RandomDescriptors(std::mt19937& rng, int rows, int max_value = 255) {
  cv::Mat d(rows, kDescriptorLength, CV_8U);
  std::uniform_int_distribution<int> value(0, max_value);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < kDescriptorLength; ++c) d.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(value(rng));
  }
  return d;
}

// One row of zeros but for `value` at column `column`: its L2 distance to
// the zero row is exactly `value`.
cv::Mat Spike(int column, int value) {
  cv::Mat d = cv::Mat::zeros(1, kDescriptorLength, CV_8U);
  d.at<std::uint8_t>(0, column) = static_cast<std::uint8_t>(value);
  return d;
}

cv::Mat Rows(std::initializer_list<cv::Mat> rows) {
  cv::Mat all;
  cv::vconcat(std::vector<cv::Mat>(rows), all);
  return all;
}

std::int32_t SquaredDistance(const cv::Mat& a, int ra, const cv::Mat& b, int rb) {
  std::int32_t sum = 0;
  for (int c = 0; c < kDescriptorLength; ++c) {
    const int d = a.at<std::uint8_t>(ra, c) - b.at<std::uint8_t>(rb, c);
    sum += d * d;
  }
  return sum;
}

// The obvious scan, ties to the lower row.
std::vector<NearestTwo> BruteForceNearestTwo(const cv::Mat& query, const cv::Mat& train) {
  std::vector<NearestTwo> out(static_cast<std::size_t>(query.rows));
  for (int q = 0; q < query.rows; ++q) {
    std::vector<std::pair<std::int32_t, int>> all;
    for (int t = 0; t < train.rows; ++t) all.push_back({SquaredDistance(query, q, train, t), t});
    std::sort(all.begin(), all.end());
    NearestTwo& n = out[static_cast<std::size_t>(q)];
    if (!all.empty()) {
      n.nearest = all[0].second;
      n.nearest_squared = all[0].first;
    }
    if (all.size() > 1) n.second_squared = all[1].first;
  }
  return out;
}

std::vector<int> BruteForceNearestQuery(const cv::Mat& query, const cv::Mat& train) {
  std::vector<int> out(static_cast<std::size_t>(train.rows), -1);
  for (int t = 0; t < train.rows; ++t) {
    std::int32_t best = NearestTwo::kNone;
    for (int q = 0; q < query.rows; ++q) {
      if (const std::int32_t d = SquaredDistance(query, q, train, t); d < best) {
        best = d;
        out[static_cast<std::size_t>(t)] = q;
      }
    }
  }
  return out;
}

void ExpectSameNeighbours(const std::vector<NearestTwo>& expected, const std::vector<NearestTwo>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(expected[i].nearest, actual[i].nearest) << "row " << i;
    EXPECT_EQ(expected[i].nearest_squared, actual[i].nearest_squared) << "row " << i;
    EXPECT_EQ(expected[i].second_squared, actual[i].second_squared) << "row " << i;
  }
}

std::vector<DistanceKernel> SupportedKernels() {
  std::vector<DistanceKernel> kernels;
  for (const DistanceKernel k : AllDistanceKernels()) {
    if (KernelSupported(k)) kernels.push_back(k);
  }
  return kernels;
}

TEST(DescriptorDistanceTest, EveryKernelEqualsBruteForceIncludingTiesAndPadding) {
  std::mt19937 rng(7);
  // Row counts off the 4-row padding (and an odd train count); duplicated
  // train rows make exact ties.
  const cv::Mat query = RandomDescriptors(rng, 37);
  cv::Mat train = RandomDescriptors(rng, 23);
  train.row(3).copyTo(train.row(17));
  train.row(5).copyTo(train.row(6));
  cv::Mat query_with_copies = query.clone();
  train.row(17).copyTo(query_with_copies.row(0));  // distance 0 to rows 3 and 17
  train.row(6).copyTo(query_with_copies.row(1));
  const std::vector<NearestTwo> expected = BruteForceNearestTwo(query_with_copies, train);
  const std::vector<int> expected_back = BruteForceNearestQuery(query_with_copies, train);
  ASSERT_EQ(expected[0].nearest, 3);
  ASSERT_EQ(expected[0].second_squared, 0);
  for (const DistanceKernel kernel : SupportedKernels()) {
    SCOPED_TRACE(KernelName(kernel));
    // Without the back direction a kernel may keep the neighbours in
    // registers; with it, it scans stored distances: both must agree.
    std::vector<NearestTwo> actual(static_cast<std::size_t>(query_with_copies.rows));
    FindNearestTwo(RowsOf(query_with_copies), RowsOf(train), actual, {}, kernel);
    ExpectSameNeighbours(expected, actual);
    std::vector<int> back(static_cast<std::size_t>(train.rows));
    FindNearestTwo(RowsOf(query_with_copies), RowsOf(train), actual, back, kernel);
    ExpectSameNeighbours(expected, actual);
    EXPECT_EQ(expected_back, back);
  }
}

TEST(DescriptorDistanceTest, TiesAcrossEvenAndOddTrainRowsKeepTheLowerRow) {
  std::mt19937 rng(31);
  const cv::Mat query = RandomDescriptors(rng, 4);
  for (const int rows : {2, 3, 5, 8}) {
    // Every train row the same: all at one distance, the nearest is row 0.
    cv::Mat train;
    cv::repeat(RandomDescriptors(rng, 1), rows, 1, train);
    for (const DistanceKernel kernel : SupportedKernels()) {
      SCOPED_TRACE(KernelName(kernel));
      std::vector<NearestTwo> out(4);
      FindNearestTwo(RowsOf(query), RowsOf(train), out, {}, kernel);
      for (const NearestTwo& n : out) {
        EXPECT_EQ(n.nearest, 0) << rows << " rows";
        EXPECT_EQ(n.second_squared, n.nearest_squared);
      }
    }
  }
}

TEST(DescriptorDistanceTest, LargestDistancesAreExact) {
  // 128 * 255^2 = 8,323,200: all-255 against all-0, the largest there is.
  const cv::Mat query = Rows({cv::Mat(1, kDescriptorLength, CV_8U, cv::Scalar(255)),
                              cv::Mat(1, kDescriptorLength, CV_8U, cv::Scalar(0))});
  const cv::Mat train = Rows({cv::Mat(1, kDescriptorLength, CV_8U, cv::Scalar(0)),
                              cv::Mat(1, kDescriptorLength, CV_8U, cv::Scalar(1))});
  for (const DistanceKernel kernel : SupportedKernels()) {
    SCOPED_TRACE(KernelName(kernel));
    std::vector<NearestTwo> out(2);
    FindNearestTwo(RowsOf(query), RowsOf(train), out, {}, kernel);
    EXPECT_EQ(out[0].nearest, 1);
    EXPECT_EQ(out[0].nearest_squared, 128 * 254 * 254);
    EXPECT_EQ(out[0].second_squared, 128 * 255 * 255);
    EXPECT_EQ(out[1].nearest, 0);
    EXPECT_EQ(out[1].nearest_squared, 0);
    EXPECT_EQ(out[1].second_squared, 128);
  }
}

TEST(DescriptorDistanceTest, EmptyAndOneRowTrain) {
  std::mt19937 rng(3);
  const cv::Mat query = RandomDescriptors(rng, 5);
  std::vector<NearestTwo> out(5);
  std::vector<int> back;
  FindNearestTwo(RowsOf(query), DescriptorRows{}, out, back);
  for (const NearestTwo& n : out) {
    EXPECT_EQ(n.nearest, -1);
    EXPECT_EQ(n.nearest_squared, NearestTwo::kNone);
  }
  const cv::Mat one = RandomDescriptors(rng, 1);
  FindNearestTwo(RowsOf(query), RowsOf(one), out, {});
  for (int q = 0; q < 5; ++q) {
    EXPECT_EQ(out[static_cast<std::size_t>(q)].nearest, 0);
    EXPECT_EQ(out[static_cast<std::size_t>(q)].nearest_squared, SquaredDistance(query, q, one, 0));
    EXPECT_EQ(out[static_cast<std::size_t>(q)].second_squared, NearestTwo::kNone);
  }
  std::vector<NearestTwo> none;
  FindNearestTwo(DescriptorRows{}, RowsOf(one), none, {});
}

// Both forms hold the same values and norms, and convert into each other;
// the bytes form's shifted norm is the squared norm less 256 times the sum.
TEST(DescriptorDistanceTest, AppendStacksMatricesInEitherForm) {
  std::mt19937 rng(5);
  const cv::Mat a = RandomDescriptors(rng, 3);
  const cv::Mat b = RandomDescriptors(rng, 6);
  for (const DescriptorRows::Form form : {DescriptorRows::Form::kWidened, DescriptorRows::Form::kBytes}) {
    DescriptorRows rows(form);
    rows.Append(a);
    rows.Append(cv::Mat());
    rows.Append(b);
    EXPECT_EQ(rows.form(), form);
    EXPECT_EQ(rows.rows(), 9);
    EXPECT_EQ(rows.padded_rows() % DescriptorRows::kRowPadding, 0);
    EXPECT_EQ(rows.value(4, 7), b.at<std::uint8_t>(1, 7));
    EXPECT_EQ(rows.squared_norms()[4], SquaredDistance(b, 1, cv::Mat::zeros(1, kDescriptorLength, CV_8U), 0));
    const DescriptorRows::Form other_form =
        form == DescriptorRows::Form::kBytes ? DescriptorRows::Form::kWidened : DescriptorRows::Form::kBytes;
    const DescriptorRows other = rows.InForm(other_form);
    ASSERT_EQ(other.form(), other_form);
    ASSERT_EQ(other.rows(), rows.rows());
    for (int r = 0; r < rows.rows(); ++r) {
      EXPECT_EQ(other.squared_norms()[r], rows.squared_norms()[r]);
      for (int k = 0; k < kDescriptorLength; ++k) ASSERT_EQ(other.value(r, k), rows.value(r, k));
    }
    const DescriptorRows& bytes = form == DescriptorRows::Form::kBytes ? rows : other;
    EXPECT_EQ(bytes.shifted_norms()[4], bytes.squared_norms()[4] - 256 * static_cast<int>(cv::sum(b.row(1))[0]));
  }
}

TEST(DescriptorDistanceTest, ListedRowsEqualTheSearchOfTheGatheredRowsOnEveryKernel) {
  std::mt19937 rng(13);
  const cv::Mat query = RandomDescriptors(rng, 41);
  cv::Mat train = RandomDescriptors(rng, 19);  // odd: the kernels' odd row out
  train.row(2).copyTo(train.row(11));        // a tie
  const DescriptorRows query_rows = RowsOf(query);
  const DescriptorRows train_rows = RowsOf(train);
  // Out of order, repeated, a short last tile, and the query's last row.
  const std::vector<int> listed = {40, 3, 3, 17, 0, 39, 22, 8, 40};
  DescriptorRows gathered;
  cv::Mat gathered_bytes;
  for (const int row : listed) {
    gathered.AppendRow(query_rows, row);
    gathered_bytes.push_back(query.row(row));
  }
  for (const DistanceKernel kernel : AllDistanceKernels()) {
    if (!KernelSupported(kernel)) continue;
    SCOPED_TRACE(KernelName(kernel));
    std::vector<NearestTwo> expected(listed.size());
    FindNearestTwo(gathered, train_rows, expected, {}, kernel);
    std::vector<NearestTwo> actual(listed.size());
    FindNearestTwoOfRows(query_rows, listed, train_rows, actual, kernel);
    ExpectSameNeighbours(expected, actual);
    ExpectSameNeighbours(BruteForceNearestTwo(gathered_bytes, train), actual);
  }
}

// What a cell search probes: the k smallest by (value, index), sorted.
std::vector<int> SmallestBySorting(const std::vector<std::int32_t>& values, std::size_t k) {
  std::vector<int> order(values.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return values[static_cast<std::size_t>(a)] < values[static_cast<std::size_t>(b)];
  });
  order.resize(k);
  return order;
}

TEST(DescriptorDistanceTest, EveryKernelPicksTheSmallestIndicesLowerIndexFirstOnTies) {
  std::mt19937 rng(11);
  // Sizes off the 16-lane vectors, down to one value; few distinct values,
  // so that ties are everywhere.
  for (const std::size_t n : {1u, 7u, 16u, 17u, 59u, 64u, 130u}) {
    for (const std::int32_t distinct : {3, 1000000}) {
      std::uniform_int_distribution<std::int32_t> value(0, distinct);
      std::vector<std::int32_t> values(n);
      for (std::int32_t& v : values) v = value(rng);
      for (const std::size_t k : {std::size_t{1}, (n + 9) / 10, n}) {
        const std::vector<int> expected = SmallestBySorting(values, k);
        for (const DistanceKernel kernel : AllDistanceKernels()) {
          if (!KernelSupported(kernel)) continue;
          SCOPED_TRACE(std::string(KernelName(kernel)) + " n " + std::to_string(n) + " k " + std::to_string(k));
          std::vector<int> actual(k, -1);
          SmallestIndices(values, actual, kernel);
          EXPECT_EQ(expected, actual);
        }
      }
    }
  }
}

// --------------------------------------------------------- ratio test

ObjectMatchOptions NoCut() {
  ObjectMatchOptions o;
  o.max_distance = 0.0;
  return o;
}

TEST(RatioTestMatchesTest, RatioIsStrict) {
  const cv::Mat query = cv::Mat::zeros(1, kDescriptorLength, CV_8U);
  // Nearest 80, second 100: 80 >= 0.8 * 100, so Lowe's test rejects it.
  EXPECT_TRUE(RatioTestMatches(query, Rows({Spike(0, 80), Spike(1, 100)}), NoCut()).empty());
  const std::vector<cv::DMatch> kept = RatioTestMatches(query, Rows({Spike(0, 100), Spike(1, 79)}), NoCut());
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].queryIdx, 0);
  EXPECT_EQ(kept[0].trainIdx, 1);
  EXPECT_FLOAT_EQ(kept[0].distance, 79.0f);
}

TEST(RatioTestMatchesTest, MaxDistanceCutsFartherCorrespondences) {
  const cv::Mat query = cv::Mat::zeros(1, kDescriptorLength, CV_8U);
  const cv::Mat train = Rows({Spike(0, 150), Spike(1, 255)});  // ratio 0.59: passes
  ObjectMatchOptions o = NoCut();
  EXPECT_EQ(RatioTestMatches(query, train, o).size(), 1u);
  o.max_distance = 150.0;  // not farther than the cut: kept
  EXPECT_EQ(RatioTestMatches(query, train, o).size(), 1u);
  o.max_distance = 149.0;
  EXPECT_TRUE(RatioTestMatches(query, train, o).empty());
}

TEST(RatioTestMatchesTest, EqualNeighboursFailTheRatioTest) {
  const cv::Mat query = cv::Mat::zeros(1, kDescriptorLength, CV_8U);
  EXPECT_TRUE(RatioTestMatches(query, Rows({Spike(0, 50), Spike(1, 50), Spike(2, 200)}), NoCut()).empty());
}

TEST(RatioTestMatchesTest, MutualKeepsOnlyTheTrainRowsOwnNearest) {
  // Both query rows have train row 0 nearest; train row 0's nearest query is row 1.
  const cv::Mat query = Rows({Spike(0, 20), Spike(0, 10)});
  const cv::Mat train = Rows({cv::Mat::zeros(1, kDescriptorLength, CV_8U), Spike(1, 200)});
  ObjectMatchOptions o = NoCut();
  EXPECT_EQ(RatioTestMatches(query, train, o).size(), 2u);
  o.mutual = true;
  const std::vector<cv::DMatch> kept = RatioTestMatches(query, train, o);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].queryIdx, 1);
  EXPECT_EQ(kept[0].trainIdx, 0);
}

TEST(RatioTestMatchesTest, NoneWithoutASecondNeighbourOrWithoutQueries) {
  std::mt19937 rng(11);
  const cv::Mat some = RandomDescriptors(rng, 4);
  EXPECT_TRUE(RatioTestMatches(some, RandomDescriptors(rng, 1), ObjectMatchOptions{}).empty());
  EXPECT_TRUE(RatioTestMatches(some, cv::Mat(), ObjectMatchOptions{}).empty());
  EXPECT_TRUE(RatioTestMatches(cv::Mat(), some, ObjectMatchOptions{}).empty());
}

TEST(RatioTestMatchesTest, EqualsBFMatcherOnRandomDescriptors) {
  std::mt19937 rng(13);
  for (const bool mutual : {false, true}) {
    ObjectMatchOptions o;
    o.mutual = mutual;
    o.max_distance = 0.0;  // random bytes are far apart
    const cv::Mat query = RandomDescriptors(rng, 53, 120);
    cv::Mat train = RandomDescriptors(rng, 41, 120);
    query.rowRange(0, 20).copyTo(train.rowRange(0, 20));  // some exact matches
    const std::vector<cv::DMatch> expected = reference::RatioTestMatches(query, train, o);
    const std::vector<cv::DMatch> actual = RatioTestMatches(query, train, o);
    ASSERT_EQ(expected.size(), actual.size()) << "mutual " << mutual;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(expected[i].queryIdx, actual[i].queryIdx);
      EXPECT_EQ(expected[i].trainIdx, actual[i].trainIdx);
      EXPECT_EQ(expected[i].distance, actual[i].distance);
    }
  }
}

// ------------------------------------------------------ object matching

StoredObject ObjectOf(const cv::Mat& descriptors, float x0 = 0.0f) {
  StoredObject o;
  o.descriptors = descriptors;
  for (int r = 0; r < descriptors.rows; ++r) o.keypoints.emplace_back(x0 + static_cast<float>(r), 2.0f * static_cast<float>(r));
  return o;
}

// A copy whose every value moved by at most +-2 (a re-observation).
cv::Mat Noisy(const cv::Mat& d, std::mt19937& rng) {
  cv::Mat n = d.clone();
  std::uniform_int_distribution<int> noise(-2, 2);
  for (int r = 0; r < n.rows; ++r) {
    for (int c = 0; c < n.cols; ++c) {
      std::uint8_t& v = n.at<std::uint8_t>(r, c);
      v = static_cast<std::uint8_t>(std::clamp(v + noise(rng), 0, 255));
    }
  }
  return n;
}

TEST(ObjectCorrespondencesTest, MinCorrespondencesAndFraction) {
  std::mt19937 rng(17);
  const cv::Mat a = RandomDescriptors(rng, 40, 120);
  cv::Mat b = RandomDescriptors(rng, 40, 120);
  Noisy(a.rowRange(0, 4), rng).copyTo(b.rowRange(0, 4));  // 4 true correspondences
  ObjectMatchOptions o;
  o.min_fraction = 0.0;
  EXPECT_EQ(ObjectCorrespondences(ObjectOf(a), ObjectOf(b), o), 4);
  o.min_correspondences = 5;
  EXPECT_EQ(ObjectCorrespondences(ObjectOf(a), ObjectOf(b), o), 0);
  o.min_correspondences = 3;
  o.min_fraction = 0.1;  // 4 of the smaller object's 40 is exactly 0.1: kept
  EXPECT_EQ(ObjectCorrespondences(ObjectOf(a), ObjectOf(b), o), 4);
  o.min_fraction = 0.11;
  EXPECT_EQ(ObjectCorrespondences(ObjectOf(a), ObjectOf(b), o), 0);
}

TEST(SceneMatcherTest, PairsAreOneToOneMostCorrespondencesFirst) {
  std::mt19937 rng(19);
  // Scene b: object 0 holds re-observations of 10 rows of a0 and 8 of a1;
  // object 1 holds 6 other rows of a1. a0 takes b0 (10), so a1 gets b1 (6).
  const cv::Mat a0 = RandomDescriptors(rng, 30, 120);
  const cv::Mat a1 = RandomDescriptors(rng, 30, 120);
  cv::Mat b0 = RandomDescriptors(rng, 40, 120);
  cv::Mat b1 = RandomDescriptors(rng, 40, 120);
  Noisy(a0.rowRange(0, 10), rng).copyTo(b0.rowRange(0, 10));
  Noisy(a1.rowRange(0, 8), rng).copyTo(b0.rowRange(10, 18));
  Noisy(a1.rowRange(10, 16), rng).copyTo(b1.rowRange(0, 6));
  const std::vector<StoredObject> a = {ObjectOf(a0), ObjectOf(a1, 100.0f)};
  const std::vector<StoredObject> b = {ObjectOf(b0, 300.0f), ObjectOf(b1, 400.0f)};
  const SceneMatch match = SceneMatcher(a, ObjectMatchOptions{}).Match(b);
  ASSERT_EQ(match.pairs.size(), 2u);
  EXPECT_EQ(match.pairs[0], (ObjectPair{0, 0, 10}));
  EXPECT_EQ(match.pairs[1], (ObjectPair{1, 1, 6}));
  // The chosen pairs' keypoints, pair by pair, in query row order.
  ASSERT_EQ(match.points_query.size(), 16u);
  EXPECT_EQ(match.points_query[0], a[0].keypoints[0]);
  EXPECT_EQ(match.points_other[0], b[0].keypoints[0]);
  EXPECT_EQ(match.points_query[10], a[1].keypoints[10]);
  EXPECT_EQ(match.points_other[15], b[1].keypoints[5]);
}

TEST(SceneMatcherTest, EmptyScenesAndObjectsWithoutDescriptors) {
  std::mt19937 rng(23);
  const std::vector<StoredObject> some = {ObjectOf(RandomDescriptors(rng, 10)), StoredObject{},
                                          ObjectOf(RandomDescriptors(rng, 12))};
  const std::vector<StoredObject> none;
  EXPECT_TRUE(MatchSceneObjects(some, none, ObjectMatchOptions{}).pairs.empty());
  EXPECT_TRUE(MatchSceneObjects(none, some, ObjectMatchOptions{}).pairs.empty());
  const SceneMatch self = MatchSceneObjects(some, some, NoCut());
  ASSERT_EQ(self.pairs.size(), 2u);  // the empty object matches nothing
  for (const ObjectPair& p : self.pairs) EXPECT_EQ(p.query, p.other);
}

// Scenes of re-observed random objects, as place_database_test builds them.
std::vector<StoredObject> SceneOfObjects(const std::vector<cv::Mat>& objects, std::mt19937& rng) {
  std::vector<StoredObject> scene;
  float x = 0.0f;
  for (const cv::Mat& d : objects) {
    scene.push_back(ObjectOf(Noisy(d, rng), x));
    x += 50.0f;
  }
  return scene;
}

TEST(SceneMatcherTest, EqualsTheBFMatcherSceneMatchingOnSyntheticScenes) {
  std::mt19937 rng(29);
  std::vector<cv::Mat> place;
  for (int i = 0; i < 14; ++i) place.push_back(RandomDescriptors(rng, 20 + 3 * i, 120));
  const std::vector<StoredObject> c = SceneOfObjects({place.begin(), place.begin() + 10}, rng);
  const SceneMatcher matcher(c, ObjectMatchOptions{});
  for (int first = 0; first < 5; ++first) {
    const std::vector<StoredObject> m = SceneOfObjects({place.begin() + first, place.begin() + first + 9}, rng);
    const SceneMatch expected = reference::MatchSceneObjects(c, m, ObjectMatchOptions{});
    const SceneMatch actual = matcher.Match(m);
    ASSERT_FALSE(expected.pairs.empty());
    EXPECT_EQ(expected.pairs, actual.pairs) << "first " << first;
    EXPECT_EQ(expected.points_query, actual.points_query);
    EXPECT_EQ(expected.points_other, actual.points_other);
  }
}

}  // namespace
}  // namespace placerec
