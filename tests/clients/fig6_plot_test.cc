// Fig. 6 drawn by the line plot: the canvas, its four series, no rows.
#include "clients/fig6_plot.h"

#include <gtest/gtest.h>

#include "clients/line_plot.h"
#include "tests/clients/plot_pixels.h"

namespace placerec::cli {
namespace {

using testing::CountPixels;

TEST(Fig6PlotTest, FourSeriesOnTheFig6Canvas) {
  std::vector<Fig6Row> rows;
  for (int i = 1; i <= 4; ++i) {
    Fig6Row r;
    r.size = 10 * i;
    r.ours_matched_ms = 2.0 + 0.5 * i;
    r.ours_unmatched_ms = 0.5 + 0.1 * i;
    r.sift_matched_ms = 2.0 + 0.8 * i;
    r.sift_unmatched_ms = 2.0 + 1.2 * i;
    rows.push_back(r);
  }
  const cv::Mat plot = DrawFig6(rows);
  EXPECT_EQ(plot.size(), cv::Size(900, 560));
  for (std::size_t i = 0; i < 4; ++i) EXPECT_GT(CountPixels(plot, PaletteStyle(i).color), 300) << i;
}

TEST(Fig6PlotTest, NoRowsDrawsTheAxesAndLegendOnly) {
  const cv::Mat plot = DrawFig6({});
  EXPECT_EQ(plot.size(), cv::Size(900, 560));
  // The legend's four entries: a short line and a marker each.
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_GT(CountPixels(plot, PaletteStyle(i).color), 10) << i;
    EXPECT_LT(CountPixels(plot, PaletteStyle(i).color), 200) << i;
  }
}

}  // namespace
}  // namespace placerec::cli
