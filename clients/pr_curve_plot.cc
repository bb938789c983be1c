#include "clients/pr_curve_plot.h"

#include <cstdio>

#include "clients/line_plot.h"

namespace placerec::cli {
namespace {

LinePlotSpec PrCurveSpec(const std::string& title) {
  LinePlotSpec spec;
  spec.title = title;
  spec.x = {.title = "recall (loop frames detected)", .max = 1.0, .ticks = 5};
  spec.y = {.title = "precision", .max = 1.0, .ticks = 5};
  spec.size = {720, 700};  // a square-ish plot area for two unit axes
  spec.legend = LegendCorner::kLeastCovered;  // curves can run through any corner
  return spec;
}

std::vector<PlotSeries> PrCurveSeries(const std::vector<PrCurve>& curves) {
  std::vector<PlotSeries> series;
  for (const PrCurve& curve : curves) {
    PlotSeries& out = series.emplace_back();
    out.label = PrCurveLegend(curve);
    out.style = PaletteStyle(series.size() - 1);
    // Above the highest score nothing is reported: no recall, nothing false.
    out.line_start = cv::Point2d(0.0, 1.0);
    for (const LoopMetrics& m : curve.points) out.points.emplace_back(m.recall, m.precision);
  }
  return series;
}

}  // namespace

std::string PrCurveLegend(const PrCurve& curve) {
  char recall[32];
  std::snprintf(recall, sizeof recall, "%.2f", FullPrecisionOnCurve(curve.points).recall);
  return curve.name + " (R@100%P " + recall + ")";
}

cv::Mat DrawPrCurves(const std::string& title, const std::vector<PrCurve>& curves) {
  return DrawLinePlot(PrCurveSpec(title), PrCurveSeries(curves));
}

Status WritePrCurvePng(const std::string& file, const std::string& title, const std::vector<PrCurve>& curves) {
  return WriteLinePlotPng(file, PrCurveSpec(title), PrCurveSeries(curves));
}

}  // namespace placerec::cli
