// The generic line plot: where data lands in the plot area, the automatic
// and fixed axis ranges, the legend's corner, and writing the PNG.
#include "clients/line_plot.h"

#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/clients/plot_pixels.h"

namespace placerec::cli {
namespace {

using ::testing::HasSubstr;
using testing::CountPixels;
using testing::PixelsBounds;

// A colour no grid, text or frame pixel has, with a marker whose centre is drawn.
const SeriesStyle kCross{cv::Scalar(10, 200, 120), cv::MARKER_CROSS};

LinePlotSpec UnitSpec() {
  LinePlotSpec spec;
  spec.title = "unit square";
  spec.x = {.title = "x", .max = 1.0, .ticks = 5};
  spec.y = {.title = "y", .max = 1.0, .ticks = 5};
  return spec;
}

cv::Vec3b At(const cv::Mat& image, cv::Point p) { return image.at<cv::Vec3b>(p); }
cv::Vec3b Bgr(const cv::Scalar& c) { return {uchar(c[0]), uchar(c[1]), uchar(c[2])}; }

TEST(LinePlotTest, TheCanvasIsTheSpecSizeWithTheAreaFramed) {
  LinePlotSpec spec = UnitSpec();
  spec.size = {640, 480};
  const cv::Mat plot = DrawLinePlot(spec, {});
  EXPECT_EQ(plot.size(), cv::Size(640, 480));
  const cv::Rect area = PlotArea(spec.size);
  EXPECT_EQ(At(plot, area.tl()), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(At(plot, area.br() - cv::Point(1, 1)), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(At(plot, {area.x + 3, area.y + 3}), cv::Vec3b(255, 255, 255));  // no legend without series
  EXPECT_EQ(CountPixels(plot, kCross.color), 0);
}

TEST(LinePlotTest, APointIsMarkedWhereItsValuesFallOnFixedAxes) {
  const std::vector<PlotSeries> series = {{"one", kCross, {{0.5, 0.25}}}};
  const cv::Mat plot = DrawLinePlot(UnitSpec(), series);
  const cv::Rect area = PlotArea(UnitSpec().size);
  const cv::Point expected(area.x + area.width / 2, area.y + area.height - area.height / 4);
  EXPECT_EQ(At(plot, expected), Bgr(kCross.color));
  EXPECT_EQ(At(plot, expected + cv::Point(0, -20)), cv::Vec3b(255, 255, 255));  // no line to anything
}

TEST(LinePlotTest, TheLineRunsFromLineStartUnmarked) {
  // From (0, 0) to (1, 1): the line crosses the area's centre.
  PlotSeries diagonal{"diagonal", kCross, {{1.0, 1.0}}, cv::Point2d(0.0, 0.0)};
  const cv::Rect area = PlotArea(UnitSpec().size);
  const cv::Mat plot = DrawLinePlot(UnitSpec(), {diagonal});
  EXPECT_EQ(At(plot, {area.x + area.width / 2, area.y + area.height / 2}), Bgr(kCross.color));
  diagonal.line_start.reset();
  const cv::Mat unjoined = DrawLinePlot(UnitSpec(), {diagonal});
  EXPECT_EQ(At(unjoined, {area.x + area.width / 2, area.y + area.height / 2}), cv::Vec3b(255, 255, 255));
  EXPECT_GT(CountPixels(plot, kCross.color), CountPixels(unjoined, kCross.color) + 100);
}

TEST(LinePlotTest, AnAutomaticAxisEndsAtTheNextRoundStepAboveTheDataAndHeadroom) {
  LinePlotSpec spec;
  spec.x = {.title = "x", .ticks = 8};                   // 45 / 8 -> step 5: the axis ends at 45
  spec.y = {.title = "y", .headroom = 1.1, .ticks = 6};  // 4.5 x 1.1 / 6 -> step 1: ends at 5
  const cv::Mat plot = DrawLinePlot(spec, {{"top", kCross, {{45.0, 4.5}}}});
  const cv::Rect area = PlotArea(spec.size);
  const cv::Point expected(area.x + area.width,
                           area.y + area.height - static_cast<int>(std::lround(0.9 * area.height)));
  EXPECT_EQ(At(plot, expected), Bgr(kCross.color));
}

TEST(LinePlotTest, TheLegendSitsInTheCornerAsked) {
  // A series without points draws only its legend entry.
  const std::vector<PlotSeries> series = {{"legend only", kCross, {}}};
  LinePlotSpec spec = UnitSpec();
  const cv::Rect area = PlotArea(spec.size);
  const cv::Point centre(area.x + area.width / 2, area.y + area.height / 2);
  for (LegendCorner corner :
       {LegendCorner::kTopLeft, LegendCorner::kTopRight, LegendCorner::kBottomLeft, LegendCorner::kBottomRight}) {
    spec.legend = corner;
    const cv::Rect drawn = PixelsBounds(DrawLinePlot(spec, series), kCross.color);
    ASSERT_FALSE(drawn.empty());
    const bool left = corner == LegendCorner::kTopLeft || corner == LegendCorner::kBottomLeft;
    const bool top = corner == LegendCorner::kTopLeft || corner == LegendCorner::kTopRight;
    EXPECT_EQ(drawn.br().x < centre.x, left) << static_cast<int>(corner);
    EXPECT_EQ(drawn.br().y < centre.y, top) << static_cast<int>(corner);
    EXPECT_TRUE(area.contains(drawn.tl()) && area.contains(drawn.br())) << static_cast<int>(corner);
  }
}

TEST(LinePlotTest, TheLeastCoveredCornerAvoidsTheLines) {
  // A line near the top edge and one near the left edge: only the bottom
  // right corner is free. The second series draws only its legend entry.
  const SeriesStyle legend_only{cv::Scalar(200, 30, 220), cv::MARKER_CROSS};
  const std::vector<PlotSeries> series = {
      {"edges", kCross, {{0.04, 0.0}, {0.04, 0.96}, {1.0, 0.96}}},
      {"legend only", legend_only, {}},
  };
  LinePlotSpec spec = UnitSpec();
  spec.legend = LegendCorner::kLeastCovered;
  const cv::Rect drawn = PixelsBounds(DrawLinePlot(spec, series), legend_only.color);
  const cv::Rect area = PlotArea(spec.size);
  ASSERT_FALSE(drawn.empty());
  EXPECT_GT(drawn.x, area.x + area.width / 2);
  EXPECT_GT(drawn.y, area.y + area.height / 2);
  // With only the lower half of the left line the top left is free, and comes first.
  const std::vector<PlotSeries> left_only = {{"left", kCross, {{0.04, 0.0}, {0.04, 0.5}}}, series[1]};
  const cv::Rect moved = PixelsBounds(DrawLinePlot(spec, left_only), legend_only.color);
  EXPECT_LT(moved.x, area.x + area.width / 2);
  EXPECT_LT(moved.y, area.y + area.height / 2);
}

TEST(LinePlotTest, PaletteStylesDifferAndCycle) {
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = i + 1; j < 4; ++j) EXPECT_NE(PaletteStyle(i).color, PaletteStyle(j).color);
  }
  EXPECT_EQ(PaletteStyle(0).color, PaletteStyle(7).color);
  EXPECT_EQ(PaletteStyle(1).marker, PaletteStyle(8).marker);
}

TEST(LinePlotTest, WrittenPngReadsBackAsTheDrawing) {
  const std::string file = ::testing::TempDir() + "line_plot_test.png";
  const std::vector<PlotSeries> series = {{"one", kCross, {{0.2, 0.4}, {0.6, 0.8}}}};
  ASSERT_TRUE(WriteLinePlotPng(file, UnitSpec(), series).ok());
  const cv::Mat read = cv::imread(file, cv::IMREAD_COLOR);
  std::filesystem::remove(file);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(cv::norm(read, DrawLinePlot(UnitSpec(), series), cv::NORM_INF), 0.0);
}

TEST(LinePlotTest, AFileThatCannotBeWrittenIsAnErrorNamingIt) {
  const Status s = WriteLinePlotPng("/nonexistent-placerec-dir/plot.png", UnitSpec(), {});
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_THAT(s.message(), HasSubstr("cannot write /nonexistent-placerec-dir/plot.png"));
}

}  // namespace
}  // namespace placerec::cli
