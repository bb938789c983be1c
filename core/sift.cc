#include "core/sift.h"

#include <opencv2/imgproc.hpp>

namespace placerec {

Status SiftOptions::Validate() const {
  if (max_features < 0) return InvalidArgumentError("sift max_features must be >= 0");
  if (octave_layers < 1) return InvalidArgumentError("sift octave_layers must be >= 1");
  if (contrast_threshold <= 0.0) return InvalidArgumentError("sift contrast_threshold must be > 0");
  if (edge_threshold <= 0.0) return InvalidArgumentError("sift edge_threshold must be > 0");
  if (sigma <= 0.0) return InvalidArgumentError("sift sigma must be > 0");
  return Status::Ok();
}

SiftExtractor::SiftExtractor(const SiftOptions& options)
    : sift_(cv::SIFT::create(options.max_features, options.octave_layers,
                             options.contrast_threshold, options.edge_threshold, options.sigma)) {}

Result<SiftFeatures> SiftExtractor::Extract(const cv::Mat& bgr) {
  SiftFeatures features;
  try {
    cv::cvtColor(bgr, gray_, cv::COLOR_BGR2GRAY);
    sift_->detectAndCompute(gray_, cv::noArray(), features.keypoints, features.descriptors);
  } catch (const cv::Exception& e) {
    return InternalError(std::string("SIFT failed: ") + e.what());
  }
  if (features.descriptors.empty()) features.descriptors.create(0, 128, CV_32F);
  return features;
}

}  // namespace placerec
