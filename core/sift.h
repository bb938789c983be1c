// SIFT keypoints and descriptors [2] (OpenCV features2d), step 1 of the
// algorithm of Section III.C.
//
//   SiftExtractor sift(options);
//   Result<SiftFeatures> f = sift.Extract(bgr);
//
// Thread-compatible: one extractor per thread.
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/status.h"

namespace placerec {

struct SiftOptions {
  int max_features = 0;              // 0 keeps every keypoint (Lowe's detector as is)
  int octave_layers = 3;             // Lowe's value
  double contrast_threshold = 0.04;  // Lowe's value
  double edge_threshold = 10.0;      // Lowe's value
  double sigma = 1.6;                // Lowe's value
  // Beyond the paper: a frame whose longer side is below this is enlarged
  // (bicubic) to it for detection and the keypoints are mapped back to the
  // frame. A 160x120 frame holds ~80 keypoints, too few for objects to be
  // re-found between views; enlarged to 480x360 it holds ~300 (measured
  // on the corridor sequence; core/README.md). 0 turns it off.
  int min_detection_side = 480;

  Status Validate() const;
};

struct SiftFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // CV_32F, one 128-float row per keypoint
};

class SiftExtractor {
 public:
  explicit SiftExtractor(const SiftOptions& options);
  // bgr: 8-bit, 3 channels. Internal error if OpenCV fails.
  Result<SiftFeatures> Extract(const cv::Mat& bgr);

 private:
  int min_detection_side_;
  cv::Ptr<cv::SIFT> sift_;
  cv::Mat gray_;  // reused across frames: first touch of fresh memory is slow here
};

}  // namespace placerec
