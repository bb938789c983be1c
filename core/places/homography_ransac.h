// The geometric check of step 5 (beyond the paper): how many of a
// candidate's correspondences one homography explains.
//
//   HomographyRansacOptions options;
//   options.threshold_px = 3.0;
//   const int inliers = HomographyInliers(points_c, points_m, options);
//
// The algorithm is OpenCV's RANSAC of cv::findHomography(..., cv::RANSAC):
// uniform samples of 4 correspondences, OpenCV's checks of a sample (no
// three points collinear, the same orientation of every triple in both
// images), a squared transfer error <= threshold^2 for an inlier, and the
// number of iterations adapted to the best inlier share at the given
// confidence (cv::RANSACUpdateNumIters), at most max_iterations. What it
// leaves out is what the check does not use: the place database reads only
// the inlier count, so there is no refinement of the best model
// (findHomography's Levenberg-Marquardt on the inliers) and no mask; a
// sample's model is the closed form through four points (the map of the
// projective basis to each side's four, one after the other's inverse)
// instead of OpenCV's 9x9 eigen decomposition, and counting stops once a
// model can no longer beat the best. Debian's OpenCV 4.6 USAC estimators are no
// alternative: USAC_PROSAC crashed the server under load (core/README.md).
//
// Deterministic: the samples come from a generator seeded by `seed`, so the
// same points give the same count on any thread and in any order of calls.
#pragma once

#include <cstdint>
#include <span>

#include <opencv2/core.hpp>

namespace placerec {

struct HomographyRansacOptions {
  double threshold_px = 3.0;                // transfer error of an inlier in `to`, pixels
  int max_iterations = 2000;                // cv::findHomography's default
  double confidence = 0.995;                // cv::findHomography's default
  std::uint64_t seed = 0x9E3779B97F4A7C15;  // the samples' generator
};

// The inliers of the best homography from -> to found by RANSAC; 0 when
// there are fewer than 4 correspondences, the spans differ in size or no
// sample gives a model.
int HomographyInliers(std::span<const cv::Point2f> from, std::span<const cv::Point2f> to,
                      const HomographyRansacOptions& options);

}  // namespace placerec
