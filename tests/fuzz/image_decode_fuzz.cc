// ReadImageHeader, the bounded DecodeImage and DecodeImageReduced
// (core/image_decode.h, core/png_rows.h) on any bytes: none may crash, what
// decodes is what the header declared, within the limits, and the reduced
// decode agrees with the whole one.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/image_decode.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

// Small limits keep each decode fast; the checks themselves do not depend on
// the numbers.
placerec::ImageLimits FuzzLimits() {
  placerec::ImageLimits limits;
  limits.max_bytes = 1 << 20;
  limits.max_side = 512;
  limits.max_pixels = 512 * 384;
  return limits;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using placerec::fuzz::Check;
  const std::span<const std::uint8_t> bytes(data, size);
  const placerec::ImageLimits limits = FuzzLimits();
  const placerec::Result<placerec::ImageHeader> header = placerec::ReadImageHeader(bytes);
  const placerec::Result<cv::Mat> image = placerec::DecodeImage(bytes, limits);
  if (!image.ok()) {
    Check(image.status().code() == placerec::StatusCode::kInvalidArgument, "a refused image is InvalidArgument");
    return 0;
  }
  Check(header.ok(), "a decoded image has a readable header");
  Check(image->cols == header->width && image->rows == header->height, "decoded size == declared size");
  Check(image->cols <= limits.max_side && image->rows <= limits.max_side, "decoded within max_side");
  Check(image->cols >= limits.min_side && image->rows >= limits.min_side, "decoded within min_side");
  Check(std::int64_t{image->cols} * image->rows <= limits.max_pixels, "decoded within max_pixels");
  Check(image->type() == CV_8UC3, "decoded to 8-bit BGR");
  // A quarter of the side: every format takes a reduction here.
  const int target_side = std::max(limits.min_side, std::max(image->cols, image->rows) / 4);
  const placerec::Result<cv::Mat> reduced = placerec::DecodeImageReduced(bytes, limits, target_side, limits.max_pixels);
  Check(reduced.ok(), "what decodes whole decodes reduced");
  Check(reduced->type() == CV_8UC3 && reduced->cols <= image->cols && reduced->rows <= image->rows,
        "the reduced decode is 8-bit BGR, no larger than the whole");
  return 0;
}
