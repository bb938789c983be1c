// Line plots drawn with OpenCV's primitives: axes with round ticks and a
// grid, axis titles (the y title turned), each series as lines joining
// markers, and a legend box.
//
//   LinePlotSpec spec;
//   spec.title = "Query efficiency";
//   spec.x.title = "database size (frames)";
//   spec.y = {.title = "precision", .max = 1.0};  // a fixed range [0, 1]
//   std::vector<PlotSeries> series = {{"ours", PaletteStyle(0), {{10, 0.9}, {20, 0.8}}}};
//   Status written = WriteLinePlotPng("plot.png", spec, series);
//
// Thread-safe (no shared state).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec::cli {

struct PlotAxis {
  std::string title;          // drawn under the x axis, turned beside the y axis
  double min = 0.0;           // where the axis starts
  std::optional<double> max = std::nullopt;  // a fixed end; none: a round value at or above the data
  double headroom = 1.0;      // without a fixed max, the data's top times this is rounded up
  int ticks = 6;              // about this many tick steps (a round step: 1, 2 or 5 x 10^k)
};

// kLeastCovered: of the four, the corner where the box hides the least of the
// series' lines and markers (the first in this order on a tie).
enum class LegendCorner { kTopLeft, kTopRight, kBottomLeft, kBottomRight, kLeastCovered };

struct LinePlotSpec {
  std::string title;                             // centred above the plot
  PlotAxis x;                                    // the horizontal axis
  PlotAxis y;                                    // the vertical axis
  cv::Size size{900, 560};                       // the canvas in pixels (Fig. 6's)
  LegendCorner legend = LegendCorner::kTopLeft;  // the plot area's corner the legend box sits in
};

struct SeriesStyle {
  cv::Scalar color{0, 0, 0};  // BGR
  int marker = 0;    // a cv::MarkerTypes
};

// The i-th of a cycle of colours and markers told apart in print.
SeriesStyle PaletteStyle(std::size_t i);

struct PlotSeries {
  std::string label;                       // the legend's text
  SeriesStyle style;                       // line and marker colour, marker shape
  std::vector<cv::Point2d> points;         // in data units, marked and joined in this order
  std::optional<cv::Point2d> line_start = std::nullopt;  // an unmarked point the line starts from (a PR curve's (0, 1))
};

// Where DrawLinePlot puts the axes' box on a canvas of `size`: the margins
// hold the title, tick labels and axis titles.
cv::Rect PlotArea(cv::Size size);

// A white canvas of spec.size with the plot. Points outside a fixed axis
// range are drawn outside the box; an empty series list draws the axes only.
cv::Mat DrawLinePlot(const LinePlotSpec& spec, const std::vector<PlotSeries>& series);

// DrawLinePlot written as PNG into `file` (replaced); Internal with the
// reason when it cannot be drawn, encoded or written.
Status WriteLinePlotPng(const std::string& file, const LinePlotSpec& spec, const std::vector<PlotSeries>& series);

}  // namespace placerec::cli
