// The fast path of core/png_rows.h: an 8-bit, non-interlaced PNG (gray,
// gray+alpha, RGB or RGBA: what cameras and OpenCV write) inflated in one
// call by libdeflate, unfiltered and averaged here. zlib's inflate, a row at
// a time inside libpng, was three quarters of a large PNG's decode
// (core/README.md "Per-frame cost bound"); libdeflate inflates the same
// stream 2.8x faster. Memory: the concatenated IDAT data (at most the
// encoded frame) and the inflated rows, height x (1 + width x channels).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include <opencv2/core.hpp>

namespace placerec {

// The frame as 8-bit BGR at 1/reduction (core/block_averager.h), alpha
// dropped and gray copied to three channels as OpenCV's IMREAD_COLOR does;
// nullopt for any PNG this path does not take (a palette, 16 or fewer than 8
// bits, interlacing) or cannot decode (a CRC or inflate error, the wrong
// amount of data, an unknown filter): libpng decides those, with its reason.
// 1 <= reduction <= BlockAverager::kMaxReduction.
std::optional<cv::Mat> DecodePngWithLibdeflate(std::span<const std::uint8_t> png, int reduction);

}  // namespace placerec
