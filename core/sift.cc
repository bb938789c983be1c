#include "core/sift.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace placerec {

Status SiftOptions::Validate() const {
  if (max_features < 0) return InvalidArgumentError("sift max_features must be >= 0");
  if (octave_layers < 1) return InvalidArgumentError("sift octave_layers must be >= 1");
  if (contrast_threshold <= 0.0) return InvalidArgumentError("sift contrast_threshold must be > 0");
  if (edge_threshold <= 0.0) return InvalidArgumentError("sift edge_threshold must be > 0");
  if (sigma <= 0.0) return InvalidArgumentError("sift sigma must be > 0");
  if (min_detection_side < 0 || min_detection_side > 4096) {
    return InvalidArgumentError("sift min_detection_side must be in [0, 4096]");
  }
  return Status::Ok();
}

SiftExtractor::SiftExtractor(const SiftOptions& options)
    : min_detection_side_(options.min_detection_side),
      sift_(cv::SIFT::create(options.max_features, options.octave_layers,
                             options.contrast_threshold, options.edge_threshold, options.sigma)) {}

Result<SiftFeatures> SiftExtractor::Extract(const cv::Mat& bgr) {
  SiftFeatures features;
  try {
    cv::cvtColor(bgr, gray_, cv::COLOR_BGR2GRAY);
    const int longer = std::max(gray_.cols, gray_.rows);
    const double scale = longer > 0 && longer < min_detection_side_
                             ? static_cast<double>(min_detection_side_) / longer
                             : 1.0;
    if (scale > 1.0) cv::resize(gray_, gray_, cv::Size(), scale, scale, cv::INTER_CUBIC);
    sift_->detectAndCompute(gray_, cv::noArray(), features.keypoints, features.descriptors);
    if (scale > 1.0) {
      for (cv::KeyPoint& kp : features.keypoints) {
        kp.pt *= static_cast<float>(1.0 / scale);
        kp.size *= static_cast<float>(1.0 / scale);
      }
    }
  } catch (const cv::Exception& e) {
    return InternalError(std::string("SIFT failed: ") + e.what());
  }
  if (features.descriptors.empty()) features.descriptors.create(0, 128, CV_32F);
  return features;
}

}  // namespace placerec
