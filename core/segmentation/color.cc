#include "core/segmentation/color.h"

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace placerec {

double CylindricalDistance(const Hsv& a, const Hsv& b) {
  const double dv = a.value - b.value;
  const double d2 = dv * dv + a.saturation * a.saturation + b.saturation * b.saturation -
                    2.0 * a.saturation * b.saturation * std::cos(a.hue - b.hue);
  return std::sqrt(std::max(0.0, d2));  // rounding can make d2 a hair below 0
}

cv::Vec3f HsvToCylinder(const Hsv& colour) {
  return cv::Vec3f(static_cast<float>(colour.value),
                   static_cast<float>(colour.saturation * std::cos(colour.hue)),
                   static_cast<float>(colour.saturation * std::sin(colour.hue)));
}

cv::Mat BgrToCylinder(const cv::Mat& bgr) {
  cv::Mat bgr_float;
  bgr.convertTo(bgr_float, CV_32FC3, 1.0 / 255.0);
  cv::Mat hsv;  // float input: H in degrees [0, 360), S and V in [0, 1]
  cv::cvtColor(bgr_float, hsv, cv::COLOR_BGR2HSV);
  constexpr float kRadiansPerDegree = static_cast<float>(std::numbers::pi / 180.0);
  hsv.forEach<cv::Vec3f>([](cv::Vec3f& p, const int*) {
    const float hue = p[0] * kRadiansPerDegree;
    const float saturation = p[1];
    p = cv::Vec3f(p[2], saturation * std::cos(hue), saturation * std::sin(hue));
  });
  return hsv;
}

void MeanHsvAccumulator::Add(const cv::Vec3f& cylinder) {
  ++count_;
  sum_value_ += cylinder[0];
  sum_saturation_ += std::hypot(cylinder[1], cylinder[2]);
  sum_s_cos_ += cylinder[1];
  sum_s_sin_ += cylinder[2];
}

void MeanHsvAccumulator::Merge(const MeanHsvAccumulator& other) {
  count_ += other.count_;
  sum_value_ += other.sum_value_;
  sum_saturation_ += other.sum_saturation_;
  sum_s_cos_ += other.sum_s_cos_;
  sum_s_sin_ += other.sum_s_sin_;
}

Hsv MeanHsvAccumulator::Mean() const {
  Hsv mean;
  if (count_ == 0) return mean;
  mean.value = sum_value_ / static_cast<double>(count_);
  mean.saturation = sum_saturation_ / static_cast<double>(count_);
  double hue = std::atan2(sum_s_sin_, sum_s_cos_);
  if (hue < 0.0) hue += 2.0 * std::numbers::pi;
  mean.hue = hue;
  return mean;
}

}  // namespace placerec
