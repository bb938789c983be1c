#include "clients/fig6_plot.h"

#include "clients/line_plot.h"

namespace placerec::cli {
namespace {

struct Fig6Series {
  const char* label;
  double Fig6Row::*value;
};

constexpr Fig6Series kFig6Series[] = {
    {"range tree, matched query", &Fig6Row::ours_matched_ms},
    {"range tree, unmatched query", &Fig6Row::ours_unmatched_ms},
    {"SIFT database, matched query", &Fig6Row::sift_matched_ms},
    {"SIFT database, unmatched query", &Fig6Row::sift_unmatched_ms},
};

LinePlotSpec Fig6Spec() {
  LinePlotSpec spec;
  spec.title = "Query efficiency: SIFT database vs. range tree (cf. Fig. 6)";
  spec.x = {.title = "database size (frames)", .ticks = 8};
  spec.y = {.title = "query time (ms)", .headroom = 1.1, .ticks = 6};  // room above the top point
  return spec;
}

std::vector<PlotSeries> Fig6PlotSeries(const std::vector<Fig6Row>& rows) {
  std::vector<PlotSeries> series;
  for (const Fig6Series& s : kFig6Series) {
    PlotSeries& out = series.emplace_back();
    out.label = s.label;
    out.style = PaletteStyle(series.size() - 1);
    for (const Fig6Row& r : rows) out.points.emplace_back(r.size, r.*s.value);
  }
  return series;
}

}  // namespace

cv::Mat DrawFig6(const std::vector<Fig6Row>& rows) { return DrawLinePlot(Fig6Spec(), Fig6PlotSeries(rows)); }

Status WriteFig6Png(const std::string& file, const std::vector<Fig6Row>& rows) {
  return WriteLinePlotPng(file, Fig6Spec(), Fig6PlotSeries(rows));
}

}  // namespace placerec::cli
