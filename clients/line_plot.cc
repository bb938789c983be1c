#include "clients/line_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clients/file_io.h"

namespace placerec::cli {
namespace {

// The margins around the plot area: title above, tick labels and axis
// titles left and below.
constexpr int kLeftMargin = 90;
constexpr int kTopMargin = 50;
constexpr int kRightMargin = 30;
constexpr int kBottomMargin = 70;

// A round tick step giving about `ticks` ticks over a range of `range`.
double NiceStep(double range, int ticks) {
  if (!(range > 0) || ticks < 1) return 1.0;
  const double raw = range / ticks;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  const double nice = norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0;
  return nice * magnitude;
}

// An axis resolved against the data: its range in data units and tick step.
struct Scale {
  double min = 0.0;
  double max = 1.0;
  double step = 1.0;
  double Fraction(double v) const { return (v - min) / (max - min); }
  std::vector<double> Ticks() const {
    std::vector<double> ticks;
    for (int i = 0; min + i * step <= max + step * 1e-6; ++i) ticks.push_back(min + i * step);
    return ticks;
  }
};

Scale Resolve(const PlotAxis& axis, double data_top) {
  Scale s;
  s.min = axis.min;
  if (axis.max) {
    s.step = NiceStep(*axis.max - axis.min, axis.ticks);
    s.max = *axis.max > axis.min ? *axis.max : axis.min + s.step;
    return s;
  }
  const double span = (data_top - axis.min) * axis.headroom;
  s.step = NiceStep(span, axis.ticks);
  s.max = axis.min + std::max(std::ceil(span / s.step), 1.0) * s.step;
  return s;
}

// The largest x and y over every point a series draws; min where there is none.
cv::Point2d DataTop(const LinePlotSpec& spec, const std::vector<PlotSeries>& series) {
  cv::Point2d top(spec.x.min, spec.y.min);
  const auto include = [&top](const cv::Point2d& p) {
    top.x = std::max(top.x, p.x);
    top.y = std::max(top.y, p.y);
  };
  for (const PlotSeries& s : series) {
    for (const cv::Point2d& p : s.points) include(p);
    if (s.line_start) include(*s.line_start);
  }
  return top;
}

struct PlotFrame {
  cv::Rect area;  // the plotting area in canvas pixels
  Scale x;
  Scale y;
  cv::Point At(double vx, double vy) const {
    return {area.x + static_cast<int>(std::lround(x.Fraction(vx) * area.width)),
            area.y + area.height - static_cast<int>(std::lround(y.Fraction(vy) * area.height))};
  }
  cv::Point At(const cv::Point2d& p) const { return At(p.x, p.y); }
};

void PutText(cv::Mat& canvas, const std::string& text, cv::Point at, double scale = 0.5) {
  cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

cv::Size TextSize(const std::string& text, double scale = 0.5) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
}

std::string TickLabel(double value) {
  char buffer[32];
  // A tick summed from steps may miss zero by a rounding error: not "-1e-17".
  std::snprintf(buffer, sizeof buffer, "%g", std::abs(value) < 1e-12 ? 0.0 : value);
  return buffer;
}

void DrawAxes(cv::Mat& canvas, const PlotFrame& f) {
  const cv::Scalar grid(225, 225, 225), black(0, 0, 0);
  for (double x : f.x.Ticks()) {
    cv::line(canvas, f.At(x, f.y.min), f.At(x, f.y.max), grid, 1);
    cv::line(canvas, f.At(x, f.y.min), f.At(x, f.y.min) + cv::Point(0, 5), black, 1);
    const std::string label = TickLabel(x);
    PutText(canvas, label, f.At(x, f.y.min) + cv::Point(-TextSize(label).width / 2, 22));
  }
  for (double y : f.y.Ticks()) {
    cv::line(canvas, f.At(f.x.min, y), f.At(f.x.max, y), grid, 1);
    cv::line(canvas, f.At(f.x.min, y), f.At(f.x.min, y) - cv::Point(5, 0), black, 1);
    const std::string label = TickLabel(y);
    PutText(canvas, label, f.At(f.x.min, y) + cv::Point(-TextSize(label).width - 9, 5));
  }
  cv::rectangle(canvas, f.area, black, 1);
}

void DrawTitles(cv::Mat& canvas, const PlotFrame& f, const LinePlotSpec& spec) {
  PutText(canvas, spec.x.title,
          {f.area.x + (f.area.width - TextSize(spec.x.title).width) / 2, canvas.rows - 18});
  // putText draws only horizontally: draw the y title on a strip and turn it.
  const cv::Size size = TextSize(spec.y.title);
  cv::Mat strip(size.height + 10, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  PutText(strip, spec.y.title, {2, size.height + 3});
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int top = f.area.y + (f.area.height - turned.rows) / 2;
  turned.copyTo(canvas(cv::Rect(8, std::max(top, 0), turned.cols, turned.rows)));
  PutText(canvas, spec.title, {(canvas.cols - TextSize(spec.title, 0.6).width) / 2, 28}, 0.6);
}

// The series in canvas pixels: line_start first, when there is one, then the points.
std::vector<cv::Point> Polyline(const PlotFrame& f, const PlotSeries& s) {
  std::vector<cv::Point> pixels;
  if (s.line_start) pixels.push_back(f.At(*s.line_start));
  for (const cv::Point2d& p : s.points) pixels.push_back(f.At(p));
  return pixels;
}

void DrawMarker(cv::Mat& canvas, cv::Point at, const SeriesStyle& style) {
  cv::drawMarker(canvas, at, style.color, style.marker, 10, 2, cv::LINE_AA);
}

void DrawSeries(cv::Mat& canvas, const PlotFrame& f, const PlotSeries& s) {
  const std::vector<cv::Point> pixels = Polyline(f, s);
  const std::size_t first_marked = s.line_start ? 1 : 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    if (i > 0) cv::line(canvas, pixels[i - 1], pixels[i], s.style.color, 2, cv::LINE_AA);
    if (i >= first_marked) DrawMarker(canvas, pixels[i], s.style);
  }
}

// How much of the series a box would hide: their lines sampled every 4
// pixels, within a marker's half size of it.
int Covered(const cv::Rect& box, const PlotFrame& f, const std::vector<PlotSeries>& series) {
  const cv::Rect grown(box.x - 5, box.y - 5, box.width + 10, box.height + 10);
  int covered = 0;
  for (const PlotSeries& s : series) {
    const std::vector<cv::Point> pixels = Polyline(f, s);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const cv::Point from = pixels[i > 0 ? i - 1 : 0], to = pixels[i];
      const int steps = std::max(std::abs(to.x - from.x), std::abs(to.y - from.y)) / 4 + 1;
      for (int k = 0; k <= steps; ++k) covered += grown.contains(from + (to - from) * k / steps) ? 1 : 0;
    }
  }
  return covered;
}

cv::Rect BoxInCorner(const cv::Rect& area, cv::Size size, LegendCorner corner) {
  constexpr int kInset = 12;
  const bool left = corner == LegendCorner::kTopLeft || corner == LegendCorner::kBottomLeft;
  const bool top = corner == LegendCorner::kTopLeft || corner == LegendCorner::kTopRight;
  const int x = left ? area.x + kInset : area.x + area.width - kInset - size.width;
  const int y = top ? area.y + kInset : area.y + area.height - kInset - size.height;
  return {cv::Point(x, y), size};
}

cv::Rect LegendBox(const PlotFrame& f, LegendCorner corner, const std::vector<PlotSeries>& series) {
  int text_width = 0;
  for (const PlotSeries& s : series) text_width = std::max(text_width, TextSize(s.label).width);
  const cv::Size size(46 + text_width + 14, 22 * static_cast<int>(series.size()) + 10);
  if (corner != LegendCorner::kLeastCovered) return BoxInCorner(f.area, size, corner);
  cv::Rect best;
  int best_covered = -1;
  for (LegendCorner c :
       {LegendCorner::kTopLeft, LegendCorner::kTopRight, LegendCorner::kBottomLeft, LegendCorner::kBottomRight}) {
    const cv::Rect box = BoxInCorner(f.area, size, c);
    const int covered = Covered(box, f, series);
    if (best_covered < 0 || covered < best_covered) {
      best = box;
      best_covered = covered;
    }
  }
  return best;
}

void DrawLegend(cv::Mat& canvas, const PlotFrame& f, LegendCorner corner, const std::vector<PlotSeries>& series) {
  if (series.empty()) return;
  const cv::Rect box = LegendBox(f, corner, series);
  cv::rectangle(canvas, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(canvas, box, cv::Scalar(120, 120, 120), 1);
  int y = box.y + 20;
  for (const PlotSeries& s : series) {
    cv::line(canvas, {box.x + 8, y - 5}, {box.x + 38, y - 5}, s.style.color, 2, cv::LINE_AA);
    DrawMarker(canvas, {box.x + 23, y - 5}, s.style);
    PutText(canvas, s.label, {box.x + 46, y});
    y += 22;
  }
}

}  // namespace

SeriesStyle PaletteStyle(std::size_t i) {
  static const SeriesStyle kPalette[] = {
      {cv::Scalar(180, 90, 20), cv::MARKER_SQUARE},       {cv::Scalar(60, 160, 40), cv::MARKER_DIAMOND},
      {cv::Scalar(40, 40, 210), cv::MARKER_TRIANGLE_UP},  {cv::Scalar(0, 140, 255), cv::MARKER_CROSS},
      {cv::Scalar(150, 50, 150), cv::MARKER_STAR},        {cv::Scalar(90, 90, 90), cv::MARKER_TILTED_CROSS},
      {cv::Scalar(150, 150, 0), cv::MARKER_TRIANGLE_DOWN},
  };
  return kPalette[i % std::size(kPalette)];
}

cv::Rect PlotArea(cv::Size size) {
  return {kLeftMargin, kTopMargin, size.width - kLeftMargin - kRightMargin,
          size.height - kTopMargin - kBottomMargin};
}

cv::Mat DrawLinePlot(const LinePlotSpec& spec, const std::vector<PlotSeries>& series) {
  cv::Mat canvas(spec.size, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Point2d top = DataTop(spec, series);
  const PlotFrame f{PlotArea(spec.size), Resolve(spec.x, top.x), Resolve(spec.y, top.y)};
  DrawAxes(canvas, f);
  for (const PlotSeries& s : series) DrawSeries(canvas, f, s);
  DrawLegend(canvas, f, spec.legend, series);
  DrawTitles(canvas, f, spec);
  return canvas;
}

Status WriteLinePlotPng(const std::string& file, const LinePlotSpec& spec, const std::vector<PlotSeries>& series) {
  std::vector<uchar> png;
  try {
    if (!cv::imencode(".png", DrawLinePlot(spec, series), png)) {
      return InternalError("cannot write " + file + ": PNG encoding failed");
    }
  } catch (const cv::Exception& e) {
    return InternalError("cannot write " + file + ": " + e.what());
  }
  return WriteFileBytes(file, std::string(png.begin(), png.end()));
}

}  // namespace placerec::cli
