// Small JPEG thumbnails of frames, stored for operators (GetScene,
// show-loop) so that nobody needs the robot's original image.
//
//   Result<std::vector<std::uint8_t>> jpeg = EncodeThumbnail(bgr, ThumbnailOptions{});
//
// Thread-safe (pure function).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec {

struct ThumbnailOptions {
  int max_side = 320;                // longer side in pixels; 320x213 shows a 768x512 frame's objects
  int quality = 80;                  // JPEG quality to start from
  std::size_t max_bytes = 48 << 10;  // bound per stored scene; quality is lowered until it fits
  Status Validate() const;
};

// The image scaled down (never up) to max_side and JPEG-encoded within
// max_bytes. InvalidArgument for an empty image; Internal when OpenCV fails
// or even the lowest quality does not fit.
Result<std::vector<std::uint8_t>> EncodeThumbnail(const cv::Mat& bgr, const ThumbnailOptions& options);

}  // namespace placerec
