// Bounded decoding of JPEG and PNG bytes.
//
//   ImageLimits limits;                       // defaults suit 768x512 robot frames
//   Result<ImageHeader> header = ReadImageHeader(bytes);   // cheap, no allocation
//   Result<cv::Mat> bgr = DecodeImage(bytes, limits);       // checks, then decodes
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

}  // namespace placerec
