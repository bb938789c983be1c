#include "core/segmentation/superpixels.h"

#include "core/segmentation/felzenszwalb.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/segmentation.hpp>
#include <opencv2/ximgproc/slic.hpp>

namespace placerec {
namespace {

// Renumbers labels to 0..count-1 in order of first appearance, so every label
// is used (FH and SLIC can both leave gaps).
int CompactLabels(cv::Mat& labels, int max_label) {
  std::vector<int> remap(static_cast<std::size_t>(max_label) + 1, -1);
  int next = 0;
  for (int y = 0; y < labels.rows; ++y) {
    int* row = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      int& slot = remap[static_cast<std::size_t>(row[x])];
      if (slot < 0) slot = next++;
      row[x] = slot;
    }
  }
  return next;
}

class FelzenszwalbSegmenter final : public SuperpixelSegmenter {
 public:
  explicit FelzenszwalbSegmenter(const SuperpixelOptions& options)
      : params_{options.fh_sigma, options.fh_k, options.fh_min_size, false} {}

  Result<SuperpixelSegmentation> Segment(const cv::Mat& bgr) override {
    SuperpixelSegmentation result;
    try {
      result.count = FelzenszwalbSegment(bgr, params_, result.labels);
    } catch (const cv::Exception& e) {
      return InternalError(std::string("graph segmentation failed: ") + e.what());
    }
    return result;
  }

 private:
  FelzenszwalbParams params_;
};

class OpenCvFelzenszwalbSegmenter final : public SuperpixelSegmenter {
 public:
  explicit OpenCvFelzenszwalbSegmenter(const SuperpixelOptions& options)
      : segmentation_(cv::ximgproc::segmentation::createGraphSegmentation(
            options.fh_sigma, options.fh_k, options.fh_min_size)) {}

  Result<SuperpixelSegmentation> Segment(const cv::Mat& bgr) override {
    SuperpixelSegmentation result;
    try {
      segmentation_->processImage(bgr, result.labels);
    } catch (const cv::Exception& e) {
      return InternalError(std::string("graph segmentation failed: ") + e.what());
    }
    double max_label = 0.0;
    cv::minMaxLoc(result.labels, nullptr, &max_label);
    result.count = CompactLabels(result.labels, static_cast<int>(max_label));
    return result;
  }

 private:
  cv::Ptr<cv::ximgproc::segmentation::GraphSegmentation> segmentation_;
};

class SlicSegmenter final : public SuperpixelSegmenter {
 public:
  explicit SlicSegmenter(const SuperpixelOptions& options) : options_(options) {}

  Result<SuperpixelSegmentation> Segment(const cv::Mat& bgr) override {
    SuperpixelSegmentation result;
    try {
      cv::Mat lab;
      cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
      cv::Ptr<cv::ximgproc::SuperpixelSLIC> slic = cv::ximgproc::createSuperpixelSLIC(
          lab, cv::ximgproc::SLICO, options_.slic_region_size, options_.slic_ruler);
      slic->iterate(options_.slic_iterations);
      slic->enforceLabelConnectivity();
      slic->getLabels(result.labels);
    } catch (const cv::Exception& e) {
      return InternalError(std::string("SLIC failed: ") + e.what());
    }
    double max_label = 0.0;
    cv::minMaxLoc(result.labels, nullptr, &max_label);
    result.count = CompactLabels(result.labels, static_cast<int>(max_label));
    return result;
  }

 private:
  SuperpixelOptions options_;
};

}  // namespace

Status SuperpixelOptions::Validate() const {
  if (fh_sigma < 0.0) return InvalidArgumentError("fh_sigma must be >= 0");
  if (fh_k <= 0.0f) return InvalidArgumentError("fh_k must be > 0");
  if (fh_min_size < 1) return InvalidArgumentError("fh_min_size must be >= 1");
  if (slic_region_size < 2) return InvalidArgumentError("slic_region_size must be >= 2");
  if (slic_ruler <= 0.0f) return InvalidArgumentError("slic_ruler must be > 0");
  if (slic_iterations < 1) return InvalidArgumentError("slic_iterations must be >= 1");
  return Status::Ok();
}

std::unique_ptr<SuperpixelSegmenter> MakeSuperpixelSegmenter(const SuperpixelOptions& options) {
  switch (options.method) {
    case SuperpixelMethod::kSlic:
      return std::make_unique<SlicSegmenter>(options);
    case SuperpixelMethod::kFelzenszwalbOpenCv:
      return std::make_unique<OpenCvFelzenszwalbSegmenter>(options);
    case SuperpixelMethod::kFelzenszwalb:
      break;
  }
  return std::make_unique<FelzenszwalbSegmenter>(options);
}

}  // namespace placerec
