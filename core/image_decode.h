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
  // JPEG only: a progressive frame (SOF2, 6, 10 or 14), whose every scan
  // libjpeg entropy-decodes into coefficients of the whole frame.
  bool progressive = false;
};

// Whether the decoder's work grows with every pixel of the frame whatever
// size it is decoded at: a PNG (every row inflated) or a progressive JPEG.
bool DecodedAtFullCost(const ImageHeader& header);

struct ImageLimits {
  // Largest encoded image accepted; a 4K JPEG at high quality is about 3 MB.
  std::size_t max_bytes = 16u << 20;
  // Largest width and height accepted, each.
  int max_side = 8192;
  // Largest width*height accepted (24 Mpx is 96 MB as BGR).
  std::int64_t max_pixels = 24'000'000;
  // Smallest width and height: below this SIFT and superpixels say nothing.
  int min_side = 16;
  // Largest width*height accepted for a frame DecodedAtFullCost, whose
  // decode time grows with its pixels (about 11 ms a megapixel for a PNG,
  // 19 for a progressive JPEG here): 8.4 Mpx keeps its answer within 3x a
  // 640x480 frame's and takes 4K UHD (3840x2160) (core/README.md "Per-frame
  // cost bound"). A baseline JPEG is decoded at a reduced scale and may use
  // all of max_pixels.
  std::int64_t max_full_decode_pixels = 8'400'000;

  // InvalidArgument when a field is out of its sane range.
  Status Validate() const;
};

// Reads the format and declared dimensions from the first bytes.
// InvalidArgument for empty input, unknown magic bytes, or a header that is
// truncated or malformed.
Result<ImageHeader> ReadImageHeader(std::span<const std::uint8_t> bytes);

// Checks a header's declared dimensions against `limits` (each side, the
// pixels, the pixels of a frame DecodedAtFullCost): InvalidArgument naming
// the limit passed.
Status CheckDeclaredSize(const ImageHeader& header, const ImageLimits& limits);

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

// The reduction DecodeImageReduced applies to an image of this header: the
// largest whose result, ceil(width / r) x ceil(height / r), still covers
// `target`; for a JPEG one of 1, 2, 4 and 8 (libjpeg's scaled inverse DCT),
// for a PNG any (core/png_rows.h averages r x r blocks as rows arrive).
int DecodeReduction(const ImageHeader& header, cv::Size target);

// As DecodeImage, but a large frame is decoded at 1/DecodeReduction of its
// size (towards BoundedSize(declared size, max_side, max_pixels,
// limits.min_side)), so the full-size pixels are never held: a 24 Mpx frame
// costs 72 MB decoded whole and 1.1 MB at 1/8. A JPEG is reduced by libjpeg,
// a PNG row by row (an interlaced PNG is decoded whole first). The caller
// brings the result down the rest of the way.
Result<cv::Mat> DecodeImageReduced(std::span<const std::uint8_t> bytes, const ImageLimits& limits, int max_side,
                                   std::int64_t max_pixels);

}  // namespace placerec
