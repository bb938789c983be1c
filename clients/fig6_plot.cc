#include "clients/fig6_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace placerec::cli {
namespace {

// ---- The plot, drawn with OpenCV's primitives.

// A round tick step giving about `ticks` ticks over [0, range].
double NiceStep(double range, int ticks) {
  if (!(range > 0)) return 1.0;
  const double raw = range / ticks;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  const double nice = norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0;
  return nice * magnitude;
}

struct PlotFrame {
  cv::Rect area;  // the plotting area in canvas pixels
  double x_max = 1.0;
  double y_max = 1.0;
  cv::Point At(double x, double y) const {
    return {area.x + static_cast<int>(std::lround(x / x_max * area.width)),
            area.y + area.height - static_cast<int>(std::lround(y / y_max * area.height))};
  }
};

struct Series {
  const char* label;
  cv::Scalar color;  // BGR
  int marker;        // cv::MarkerTypes
  double Fig6Row::*value;
};

const std::vector<Series>& Fig6Series() {
  static const std::vector<Series> series = {
      {"range tree, matched query", cv::Scalar(180, 90, 20), cv::MARKER_SQUARE, &Fig6Row::ours_matched_ms},
      {"range tree, unmatched query", cv::Scalar(60, 160, 40), cv::MARKER_DIAMOND, &Fig6Row::ours_unmatched_ms},
      {"SIFT database, matched query", cv::Scalar(40, 40, 210), cv::MARKER_TRIANGLE_UP, &Fig6Row::sift_matched_ms},
      {"SIFT database, unmatched query", cv::Scalar(0, 140, 255), cv::MARKER_CROSS, &Fig6Row::sift_unmatched_ms},
  };
  return series;
}

void PutText(cv::Mat& canvas, const std::string& text, cv::Point at, double scale = 0.5) {
  cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

cv::Size TextSize(const std::string& text, double scale = 0.5) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
}

std::string TickLabel(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

void DrawAxes(cv::Mat& canvas, const PlotFrame& f, double x_step, double y_step) {
  const cv::Scalar grid(225, 225, 225), black(0, 0, 0);
  for (double x = 0; x <= f.x_max + 1e-9; x += x_step) {
    cv::line(canvas, f.At(x, 0), f.At(x, f.y_max), grid, 1);
    cv::line(canvas, f.At(x, 0), f.At(x, 0) + cv::Point(0, 5), black, 1);
    const std::string label = TickLabel(x);
    PutText(canvas, label, f.At(x, 0) + cv::Point(-TextSize(label).width / 2, 22));
  }
  for (double y = 0; y <= f.y_max + 1e-9; y += y_step) {
    cv::line(canvas, f.At(0, y), f.At(f.x_max, y), grid, 1);
    cv::line(canvas, f.At(0, y), f.At(0, y) - cv::Point(5, 0), black, 1);
    const std::string label = TickLabel(y);
    PutText(canvas, label, f.At(0, y) + cv::Point(-TextSize(label).width - 9, 5));
  }
  cv::rectangle(canvas, f.area, black, 1);
}

void DrawAxisTitles(cv::Mat& canvas, const PlotFrame& f) {
  const std::string x_title = "database size (frames)";
  PutText(canvas, x_title, {f.area.x + (f.area.width - TextSize(x_title).width) / 2, canvas.rows - 18});
  // putText draws only horizontally: draw the y title on a strip and turn it.
  const std::string y_title = "query time (ms)";
  const cv::Size size = TextSize(y_title);
  cv::Mat strip(size.height + 10, size.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  PutText(strip, y_title, {2, size.height + 3});
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int top = f.area.y + (f.area.height - turned.rows) / 2;
  turned.copyTo(canvas(cv::Rect(8, std::max(top, 0), turned.cols, turned.rows)));
  const std::string title = "Query efficiency: SIFT database vs. range tree (cf. Fig. 6)";
  PutText(canvas, title, {(canvas.cols - TextSize(title, 0.6).width) / 2, 28}, 0.6);
}

void DrawSeries(cv::Mat& canvas, const PlotFrame& f, const std::vector<Fig6Row>& rows) {
  for (const Series& s : Fig6Series()) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const cv::Point p = f.At(rows[i].size, rows[i].*s.value);
      if (i > 0) cv::line(canvas, f.At(rows[i - 1].size, rows[i - 1].*s.value), p, s.color, 2, cv::LINE_AA);
      cv::drawMarker(canvas, p, s.color, s.marker, 10, 2, cv::LINE_AA);
    }
  }
}

void DrawLegend(cv::Mat& canvas, const PlotFrame& f) {
  const int line_height = 22;
  const int width = 290;
  const cv::Rect box(f.area.x + 12, f.area.y + 12, width,
                     line_height * static_cast<int>(Fig6Series().size()) + 10);
  cv::rectangle(canvas, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(canvas, box, cv::Scalar(120, 120, 120), 1);
  int y = box.y + 20;
  for (const Series& s : Fig6Series()) {
    cv::line(canvas, {box.x + 8, y - 5}, {box.x + 38, y - 5}, s.color, 2, cv::LINE_AA);
    cv::drawMarker(canvas, {box.x + 23, y - 5}, s.color, s.marker, 10, 2, cv::LINE_AA);
    PutText(canvas, s.label, {box.x + 46, y});
    y += line_height;
  }
}

}  // namespace

cv::Mat DrawFig6(const std::vector<Fig6Row>& rows) {
  cv::Mat canvas(560, 900, CV_8UC3, cv::Scalar(255, 255, 255));
  PlotFrame f;
  f.area = cv::Rect(90, 50, canvas.cols - 90 - 30, canvas.rows - 50 - 70);
  double y_top = 0.0;
  for (const Fig6Row& r : rows) {
    for (const Series& s : Fig6Series()) y_top = std::max(y_top, r.*s.value);
  }
  const double x_step = NiceStep(rows.back().size, 8);
  const double y_step = NiceStep(y_top * 1.1, 6);
  f.x_max = std::ceil(rows.back().size / x_step) * x_step;
  f.y_max = std::max(std::ceil(y_top * 1.1 / y_step), 1.0) * y_step;
  DrawAxes(canvas, f, x_step, y_step);
  DrawSeries(canvas, f, rows);
  DrawLegend(canvas, f);
  DrawAxisTitles(canvas, f);
  return canvas;
}

Status WriteFig6Png(const std::string& file, const std::vector<Fig6Row>& rows) {
  try {
    if (!cv::imwrite(file, DrawFig6(rows))) return NotFoundError("cannot write " + file);
  } catch (const cv::Exception& e) {
    return NotFoundError("cannot write " + file + ": " + e.what());
  }
  return Status::Ok();
}

}  // namespace placerec::cli
