// Averages each block of reduction x reduction pixels of a frame given a
// row at a time, so a reduced frame is made without the whole one ever
// being held: each column byte is summed over a block's rows as they come
// (one vectorisable add a byte, whatever the channel order) and, at the
// block's last row, each block of reduction columns is summed and its mean
// written as 8-bit BGR. The result is ceil(width / r) x ceil(height / r); an
// edge block averages the pixels it has. At reduction 1 each row is only
// converted to BGR.
//
//   BlockAverager averager(width, height, 4, PixelLayout::kRgba);
//   for (int y = 0; y < height; ++y) averager.AddRow(y, row(y));
//   cv::Mat bgr = averager.reduced();
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace placerec {

// The bytes of one input pixel, and what becomes of them.
enum class PixelLayout {
  kGray,       // 1 byte, copied to the three channels
  kGrayAlpha,  // 2: gray, alpha dropped
  kRgb,        // 3
  kRgba,       // 4: alpha dropped
  kBgr,        // 3, as OpenCV holds them
};

int BytesPerPixel(PixelLayout layout);

class BlockAverager {
 public:
  // A larger reduction could overflow a block's 32-bit sums (255 x r^2).
  static constexpr int kMaxReduction = 4096;

  // 1 <= reduction <= kMaxReduction; width and height positive.
  BlockAverager(int width, int height, int reduction, PixelLayout layout);

  // Row y (rows in order, 0 first) of width x BytesPerPixel(layout) bytes.
  void AddRow(int y, const std::uint8_t* row);

  cv::Mat& reduced() { return reduced_; }

 private:
  void CopyAsBgr(const std::uint8_t* row, std::uint8_t* bgr) const;
  void WriteBlockRow(int y);

  int width_, height_, reduction_;
  PixelLayout layout_;
  int bytes_per_pixel_;
  cv::Mat reduced_;
  std::vector<std::uint32_t> column_sums_;
};

}  // namespace placerec
