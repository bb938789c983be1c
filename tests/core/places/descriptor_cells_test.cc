// The cells of one frame's descriptors (core/places/descriptor_cells.h):
// exact where they must be (small frames, every cell probed), never closer
// than the truth, and on real photos nearly every ratio-test match of the
// exhaustive search found.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/descriptor_cells.h"
#include "core/places/frame_matcher.h"
#include "core/places/object_matcher.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

// SIFT-like rows: a few large values among small ones, reproducible.
DescriptorRows RandomRows(int rows, unsigned seed) {
  cv::Mat values(rows, kDescriptorLength, CV_8U);
  cv::RNG rng(seed);
  for (int r = 0; r < rows; ++r) {
    for (int d = 0; d < kDescriptorLength; ++d) {
      const int value = rng.uniform(0, 8) == 0 ? rng.uniform(40, 160) : rng.uniform(0, 20);
      values.at<std::uint8_t>(r, d) = static_cast<std::uint8_t>(value);
    }
  }
  DescriptorRows out;
  out.Append(values);
  return out;
}

std::vector<NearestTwo> Exhaustive(const DescriptorRows& query, const DescriptorRows& frame) {
  std::vector<NearestTwo> out(static_cast<std::size_t>(query.rows()));
  FindNearestTwo(query, frame, out, {});
  return out;
}

std::vector<NearestTwo> ThroughCells(const DescriptorRows& query, const DescriptorCells& cells) {
  std::vector<NearestTwo> out(static_cast<std::size_t>(query.rows()));
  cells.FindNearestTwo(query, out);
  return out;
}

void ExpectSame(const std::vector<NearestTwo>& a, const std::vector<NearestTwo>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].nearest, b[i].nearest) << "row " << i;
    EXPECT_EQ(a[i].nearest_squared, b[i].nearest_squared) << "row " << i;
    EXPECT_EQ(a[i].second_squared, b[i].second_squared) << "row " << i;
  }
}

TEST(DescriptorCells, SmallFramesAreSearchedExhaustively) {
  const DescriptorRows frame = RandomRows(300, 1);
  const DescriptorRows query = RandomRows(50, 2);
  const DescriptorCells cells(frame, DescriptorCellsOptions{});
  EXPECT_EQ(cells.cells(), 0);
  ExpectSame(ThroughCells(query, cells), Exhaustive(query, frame));
}

TEST(DescriptorCells, ProbingEveryCellIsExact) {
  const DescriptorRows frame = RandomRows(900, 3);
  const DescriptorRows query = RandomRows(101, 4);
  DescriptorCellsOptions options;
  options.probe_share = 1.0;
  const DescriptorCells cells(frame, options);
  EXPECT_EQ(cells.cells(), 900 / options.rows_per_cell);
  EXPECT_EQ(cells.probes(), cells.cells());
  ExpectSame(ThroughCells(query, cells), Exhaustive(query, frame));
}

TEST(DescriptorCells, NeverCloserThanTheExhaustiveSearch) {
  const DescriptorRows frame = RandomRows(1500, 5);
  const DescriptorRows query = RandomRows(200, 6);
  const DescriptorCells cells(frame, DescriptorCellsOptions{});
  ASSERT_GT(cells.cells(), 0);
  EXPECT_LT(cells.probes(), cells.cells());
  const std::vector<NearestTwo> exact = Exhaustive(query, frame);
  const std::vector<NearestTwo> approximate = ThroughCells(query, cells);
  for (std::size_t i = 0; i < exact.size(); ++i) {
    ASSERT_GE(approximate[i].nearest, 0);
    ASSERT_LT(approximate[i].nearest, frame.rows());
    EXPECT_GE(approximate[i].nearest_squared, exact[i].nearest_squared);
    EXPECT_GE(approximate[i].second_squared, exact[i].second_squared);
    EXPECT_GE(approximate[i].second_squared, approximate[i].nearest_squared);
  }
}

TEST(DescriptorCells, OptionsAreValidated) {
  EXPECT_TRUE(DescriptorCellsOptions{}.Validate().ok());
  DescriptorCellsOptions bad;
  bad.probe_share = 0.0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = DescriptorCellsOptions{};
  bad.rows_per_cell = 0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = DescriptorCellsOptions{};
  bad.refinements = -1;
  EXPECT_FALSE(bad.Validate().ok());
  PlaceDatabaseOptions database;
  database.frame_cells.exact_below = -1;
  EXPECT_FALSE(database.Validate().ok());
}

// Castle-P30 0002 as the current frame, 0001's stored descriptors as the
// candidate: the ratio-test matches of step 5 through the cells against the
// exhaustive search.
TEST(DescriptorCells, OnPhotosNearlyEveryRatioTestMatchIsFound) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<std::string> castle = testing::StrechaImages("strecha-768/castle-P30");
  ASSERT_GE(castle.size(), 3u);
  Pipeline pipeline(PipelineOptions{});
  Result<SceneDescription> current = pipeline.DescribeEncoded(testing::ReadFileBytes(castle[2]));
  Result<SceneDescription> earlier = pipeline.DescribeEncoded(testing::ReadFileBytes(castle[1]));
  ASSERT_TRUE(current.ok() && earlier.ok());
  DescriptorRows frame;
  frame.Append(QueryFrameOf(*current).descriptors);
  const StackedDescriptors stored(ToStoredScene(*earlier, RobotId{"r1"}, 0.0).objects);
  const DescriptorCells cells(frame, DescriptorCellsOptions{});
  ASSERT_GT(cells.cells(), 0) << frame.rows() << " keypoints";
  const std::vector<NearestTwo> exact = Exhaustive(stored.rows, frame);
  const std::vector<NearestTwo> approximate = ThroughCells(stored.rows, cells);
  const ObjectMatchOptions options = PlaceDatabaseOptions{}.frame_matching;
  int exact_matches = 0, found = 0;
  for (std::size_t i = 0; i < exact.size(); ++i) {
    if (!RatioTestDistance(exact[i], options)) continue;
    ++exact_matches;
    if (RatioTestDistance(approximate[i], options) && approximate[i].nearest == exact[i].nearest) ++found;
  }
  std::printf("castle 0002 (%d keypoints, %d cells, %d probed) against 0001's %d stored: %d of %d matches found\n",
              frame.rows(), cells.cells(), cells.probes(), stored.rows.rows(), found, exact_matches);
  ASSERT_GT(exact_matches, 100);
  EXPECT_GE(found, 0.97 * exact_matches);
}

}  // namespace
}  // namespace placerec
