// Reading drawn plots in tests: how many pixels are exactly one colour (the
// centre of an anti-aliased line or marker is), and where they are.
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace placerec::testing {

// The pixels of `image` (BGR) equal to `color`.
inline int CountPixels(const cv::Mat& image, const cv::Scalar& color) {
  cv::Mat mask;
  cv::inRange(image, color, color, mask);
  return cv::countNonZero(mask);
}

// The smallest rectangle holding every pixel equal to `color`; empty when none is.
inline cv::Rect PixelsBounds(const cv::Mat& image, const cv::Scalar& color) {
  cv::Mat mask;
  cv::inRange(image, color, color, mask);
  std::vector<cv::Point> points;
  cv::findNonZero(mask, points);
  return points.empty() ? cv::Rect() : cv::boundingRect(points);
}

}  // namespace placerec::testing
