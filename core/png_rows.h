// A PNG decoded row by row, each block of reduction x reduction pixels
// averaged as its rows arrive (core/block_averager.h), so a large PNG never
// exists at full size. An 8-bit one is inflated whole by libdeflate
// (core/png_deflate.h: its inflated rows, 25 MB at 8.4 Mpx RGB, instead of
// 72 MB of BGR at 24 Mpx); any other, and any the fast path declines, is read
// by libpng a row at a time (one row and the reduced image). The result is what OpenCV's
// imdecode(IMREAD_COLOR) gives at reduction 1 (8-bit BGR: palettes
// expanded, gray copied to three channels, alpha dropped, 16-bit samples cut
// to their high byte), at ceil(width / r) x ceil(height / r) (an edge block
// averages the pixels it has).
//
//   Result<cv::Mat> bgr = DecodePngRows(bytes, 4);   // bytes: a whole, checked PNG
//
// An interlaced (Adam7) PNG cannot be read a row at a time; the caller
// decodes those whole (IsInterlacedPng). Thread-safe.
#pragma once

#include <cstdint>
#include <span>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec {

// Whether the IHDR of this PNG (its first 33 bytes, checked by the caller)
// declares Adam7 interlacing.
bool IsInterlacedPng(std::span<const std::uint8_t> png);

// InvalidArgument with libpng's reason for corrupt data (a CRC mismatch, a
// truncated stream, an unknown filter); reduction must be >= 1.
Result<cv::Mat> DecodePngRows(std::span<const std::uint8_t> png, int reduction);

}  // namespace placerec
