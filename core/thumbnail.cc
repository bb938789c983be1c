#include "core/thumbnail.h"

#include <algorithm>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace placerec {

Status ThumbnailOptions::Validate() const {
  if (max_side < 16 || max_side > 4096) return InvalidArgumentError("thumbnail max_side must be in [16, 4096]");
  if (quality < 10 || quality > 100) return InvalidArgumentError("thumbnail quality must be in [10, 100]");
  if (max_bytes < 1024) return InvalidArgumentError("thumbnail max_bytes must be >= 1024");
  return Status::Ok();
}

Result<std::vector<std::uint8_t>> EncodeThumbnail(const cv::Mat& bgr, const ThumbnailOptions& options) {
  if (bgr.empty()) return InvalidArgumentError("thumbnail of an empty image");
  try {
    const double scale = std::min(1.0, static_cast<double>(options.max_side) / std::max(bgr.cols, bgr.rows));
    cv::Mat small;
    cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<std::uint8_t> jpeg;
    for (int quality = options.quality; quality >= 10; quality -= 15) {
      if (!cv::imencode(".jpg", small, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality})) {
        return InternalError("thumbnail: JPEG encoding failed");
      }
      if (jpeg.size() <= options.max_bytes) return jpeg;
    }
    return InternalError("thumbnail: does not fit in " + std::to_string(options.max_bytes) + " bytes");
  } catch (const cv::Exception& e) {
    return InternalError(std::string("thumbnail: ") + e.what());
  }
}

}  // namespace placerec
