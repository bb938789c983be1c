// ReadImageHeader and the bounded DecodeImage (core/image_decode.h) on any
// bytes: neither may crash, and what decodes is what the header declared,
// within the limits.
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
  return 0;
}
