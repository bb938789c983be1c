// Precision-recall plots of hand-made curves: the legend's recall at 100%
// precision, the PNG written and read back, and a path that cannot be written.
#include "clients/pr_curve_plot.h"

#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "clients/line_plot.h"
#include "tests/clients/plot_pixels.h"

namespace placerec::cli {
namespace {

using ::testing::HasSubstr;
using testing::CountPixels;

LoopMetrics Point(double threshold, int false_detections, double recall, double precision) {
  LoopMetrics m;
  m.threshold = threshold;
  m.false_detections = false_detections;
  m.recall = recall;
  m.precision = precision;
  return m;
}

// Precision 1 up to recall 0.93, then a false detection.
PrCurve Ours() {
  return {"ours", {Point(0.9, 0, 0.4, 1.0), Point(0.7, 0, 0.93, 1.0), Point(0.5, 1, 1.0, 0.9)}};
}

// A false detection at the top score: precision 1 is never reached.
PrCurve Baseline() {
  return {"sift-db", {Point(0.8, 1, 0.0, 0.0), Point(0.6, 1, 0.5, 0.5), Point(0.3, 3, 0.75, 0.4)}};
}

TEST(PrCurvePlotTest, TheLegendGivesRecallAtFullPrecision) {
  EXPECT_EQ(PrCurveLegend(Ours()), "ours (R@100%P 0.93)");
  EXPECT_EQ(PrCurveLegend(Baseline()), "sift-db (R@100%P 0.00)");
  EXPECT_EQ(PrCurveLegend({"none", {}}), "none (R@100%P 0.00)");
}

TEST(PrCurvePlotTest, TwoCurvesAreWrittenAsAPngThatIsNotBlank) {
  const std::vector<PrCurve> curves = {Ours(), Baseline()};
  const std::string file = ::testing::TempDir() + "pr_curve_plot_test.png";
  const Status written = WritePrCurvePng(file, "castle-P30: loop closing", curves);
  ASSERT_TRUE(written.ok()) << written.message();
  const cv::Mat read = cv::imread(file, cv::IMREAD_COLOR);
  std::filesystem::remove(file);
  ASSERT_FALSE(read.empty());
  const cv::Mat drawn = DrawPrCurves("castle-P30: loop closing", curves);
  EXPECT_EQ(read.size(), drawn.size());
  EXPECT_GE(read.cols, 600);
  EXPECT_GE(read.rows, 600);
  EXPECT_EQ(cv::norm(read, drawn, cv::NORM_INF), 0.0);
  // Not blank: each detector's colour drawn (its line, markers and legend entry).
  EXPECT_GT(CountPixels(read, PaletteStyle(0).color), 500);
  EXPECT_GT(CountPixels(read, PaletteStyle(1).color), 500);
  EXPECT_EQ(CountPixels(read, PaletteStyle(2).color), 0);  // no third curve
  cv::Mat gray;
  cv::cvtColor(read, gray, cv::COLOR_BGR2GRAY);
  EXPECT_GT(read.total() - cv::countNonZero(gray == 255), read.total() / 50);
}

TEST(PrCurvePlotTest, EachCurveStartsAtRecallZeroPrecisionOne) {
  // One point at (1, 1): the line along the top edge from (0, 1) to it.
  const PrCurve flat{"flat", {Point(0.5, 0, 1.0, 1.0)}};
  const cv::Mat plot = DrawPrCurves("flat", {flat});
  const cv::Rect area = PlotArea(plot.size());
  const cv::Vec3b color = plot.at<cv::Vec3b>(area.y, area.x + area.width / 2);
  const cv::Scalar expected = PaletteStyle(0).color;
  EXPECT_EQ(color, cv::Vec3b(uchar(expected[0]), uchar(expected[1]), uchar(expected[2])));
}

TEST(PrCurvePlotTest, APathThatCannotBeWrittenIsAnErrorNamingIt) {
  const std::string file = "/nonexistent-placerec-dir/castle-P30-pr.png";
  const Status s = WritePrCurvePng(file, "castle-P30", {Ours()});
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("cannot write " + file));
  EXPECT_THAT(s.message(), HasSubstr("No such file or directory"));
  const Status directory = WritePrCurvePng(::testing::TempDir(), "castle-P30", {Ours()});
  EXPECT_FALSE(directory.ok());
}

}  // namespace
}  // namespace placerec::cli
