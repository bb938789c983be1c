// Bounded decoding of JPEG and PNG bytes.
//
//   ImageLimits limits;                       // defaults suit 768x512 robot frames
//   Result<ImageHeader> header = ReadImageHeader(bytes);   // cheap, no allocation
//   Result<cv::Mat> bgr = DecodeImage(bytes, limits);       // checks, then decodes
//   Result<cv::Mat> small = DecodeImageReduced(bytes, limits, 1024, 524'288);  // JPEG at 1/2..1/8
//
// Every check runs before any allocation proportional to the image: the byte
// count, the magic bytes (only JPEG and PNG are accepted, since Debian's
// imgcodecs would otherwise pick any of a dozen decoders from the first bytes),
// and the width and height declared in the JPEG SOF or PNG IHDR header.
// Thread-safe (pure functions).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec {

enum class ImageFormat { kJpeg, kPng };

// What the header declares, read without decoding the pixels.
struct ImageHeader {
  ImageFormat format = ImageFormat::kJpeg;
  int width = 0;   // pixels, as declared in SOF (JPEG) or IHDR (PNG)
  int height = 0;  // pixels, as declared
};

struct ImageLimits {
  // Largest encoded image accepted; a 4K JPEG at high quality is about 3 MB.
  std::size_t max_bytes = 16u << 20;
  // Largest width and height accepted, each.
  int max_side = 8192;
  // Largest width*height accepted (24 Mpx is 96 MB as BGR).
  std::int64_t max_pixels = 24'000'000;
  // Smallest width and height: below this SIFT and superpixels say nothing.
  int min_side = 16;

  // InvalidArgument when a field is out of its sane range.
  Status Validate() const;
};

// Reads the format and declared dimensions from the first bytes.
// InvalidArgument for empty input, unknown magic bytes, or a header that is
// truncated or malformed.
Result<ImageHeader> ReadImageHeader(std::span<const std::uint8_t> bytes);

// Checks `bytes` against `limits` (size, magic, declared dimensions), then
// decodes to an 8-bit 3-channel BGR image. InvalidArgument for anything
// refused or undecodable (including a truncated body); the decoded image's
// dimensions must equal the declared ones.
Result<cv::Mat> DecodeImage(std::span<const std::uint8_t> bytes, const ImageLimits& limits);

// The size a frame of size `full` is analysed at: its own when its longer
// side is within `max_side` and its area within `max_pixels`, else the
// largest of the same aspect within both; never below `min_side` a side.
// A bound <= 0 is no bound.
cv::Size BoundedSize(cv::Size full, int max_side, std::int64_t max_pixels, int min_side);

// The reduction (1, 2, 4 or 8) DecodeImageReduced applies to an image of
// this header: for a JPEG the largest whose result, ceil(width / r) x
// ceil(height / r), still covers `target`; 1 for PNG, which libpng cannot
// decode at a reduced scale.
int DecodeReduction(const ImageHeader& header, cv::Size target);

// As DecodeImage, but a large JPEG is decoded by libjpeg at 1/2, 1/4 or 1/8
// of its size (DecodeReduction towards BoundedSize(declared size, max_side,
// max_pixels, limits.min_side)), so the full-size pixels are never held: a
// 24 Mpx frame costs 72 MB decoded whole and 1.1 MB at 1/8. The caller
// brings the result down the rest of the way.
Result<cv::Mat> DecodeImageReduced(std::span<const std::uint8_t> bytes, const ImageLimits& limits, int max_side,
                                   std::int64_t max_pixels);

}  // namespace placerec
