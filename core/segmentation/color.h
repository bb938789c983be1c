// Colour measures of the jigsaw-puzzle segmentation: mean HSV of a set of
// pixels and the cylindrical HSV distance of eq. (2) of the paper.
// Thread-safe (pure functions and value types).
#pragma once

#include <opencv2/core.hpp>

namespace placerec {

// A colour in HSV: hue as an angle in radians, saturation and value in [0, 1].
struct Hsv {
  double hue = 0.0;         // radians, [0, 2*pi)
  double saturation = 0.0;  // [0, 1]
  double value = 0.0;       // [0, 1]
};

// Eq. (2): D_cyl = sqrt(dV^2 + S_i^2 + S_j^2 - 2 S_i S_j cos(dH)), the distance
// between the two colours as points of the HSV cylinder. Range [0, sqrt(5)].
double CylindricalDistance(const Hsv& a, const Hsv& b);

// The point of the HSV cylinder as Cartesian coordinates (V, S cos H, S sin H):
// the Euclidean distance of two such points is exactly eq. (2).
cv::Vec3f HsvToCylinder(const Hsv& colour);

// Converts an 8-bit BGR image to CV_32FC3 cylinder coordinates (V, S cos H,
// S sin H) per pixel, the form in which eq. (2) is a Euclidean distance.
cv::Mat BgrToCylinder(const cv::Mat& bgr);

// Accumulates pixels' HSV into a mean colour. The hue is averaged as an angle
// (a circular mean), each pixel's hue weighted by its saturation: a grey pixel
// has no hue to contribute (OpenCV reports hue 0 for it, which would otherwise
// pull every greyish region towards red).
class MeanHsvAccumulator {
 public:
  // cylinder: the pixel as from BgrToCylinder.
  void Add(const cv::Vec3f& cylinder);
  void Merge(const MeanHsvAccumulator& other);
  Hsv Mean() const;
  long count() const { return count_; }

 private:
  long count_ = 0;
  double sum_value_ = 0.0;
  double sum_saturation_ = 0.0;
  double sum_s_cos_ = 0.0;  // sum of S cos H: the saturation-weighted hue vector
  double sum_s_sin_ = 0.0;
};

}  // namespace placerec
