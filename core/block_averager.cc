#include "core/block_averager.h"

#include <algorithm>

namespace placerec {
namespace {

// Where B, G and R of the output come from among a pixel's input bytes.
struct ChannelSource {
  int blue, green, red;
};

ChannelSource SourceOf(PixelLayout layout) {
  switch (layout) {
    case PixelLayout::kGray:
    case PixelLayout::kGrayAlpha:
      return {0, 0, 0};
    case PixelLayout::kRgb:
    case PixelLayout::kRgba:
      return {2, 1, 0};
    case PixelLayout::kBgr:
      break;
  }
  return {0, 1, 2};
}

}  // namespace

int BytesPerPixel(PixelLayout layout) {
  switch (layout) {
    case PixelLayout::kGray:
      return 1;
    case PixelLayout::kGrayAlpha:
      return 2;
    case PixelLayout::kRgba:
      return 4;
    case PixelLayout::kRgb:
    case PixelLayout::kBgr:
      break;
  }
  return 3;
}

BlockAverager::BlockAverager(int width, int height, int reduction, PixelLayout layout)
    : width_(width),
      height_(height),
      reduction_(reduction),
      layout_(layout),
      bytes_per_pixel_(BytesPerPixel(layout)),
      reduced_((height + reduction - 1) / reduction, (width + reduction - 1) / reduction, CV_8UC3),
      column_sums_(reduction > 1 ? static_cast<std::size_t>(width) * static_cast<std::size_t>(bytes_per_pixel_) : 0,
                   0) {}

void BlockAverager::AddRow(int y, const std::uint8_t* row) {
  if (reduction_ == 1) {
    CopyAsBgr(row, reduced_.ptr<std::uint8_t>(y));
    return;
  }
  std::uint32_t* sums = column_sums_.data();
  const std::size_t bytes = column_sums_.size();
  for (std::size_t i = 0; i < bytes; ++i) sums[i] += row[i];
  if ((y + 1) % reduction_ == 0 || y + 1 == height_) WriteBlockRow(y);
}

// Each block's mean of every input byte, for a pixel of Bpp bytes.
template <int Bpp>
void WriteMeans(const std::uint32_t* column_sums, int width, int reduction, int rows, ChannelSource source,
                cv::Mat& reduced, int block_row) {
  std::uint8_t* out = reduced.ptr<std::uint8_t>(block_row);
  for (int block = 0; block < reduced.cols; ++block) {
    const int first = block * reduction;
    const int columns = std::min(reduction, width - first);
    std::uint32_t sums[Bpp] = {};
    const std::uint32_t* column = column_sums + static_cast<std::ptrdiff_t>(first) * Bpp;
    for (int x = 0; x < columns; ++x, column += Bpp) {
      for (int b = 0; b < Bpp; ++b) sums[b] += column[b];
    }
    const auto count = static_cast<std::uint32_t>(rows * columns);
    out[3 * block] = static_cast<std::uint8_t>((sums[source.blue] + count / 2) / count);
    out[3 * block + 1] = static_cast<std::uint8_t>((sums[source.green] + count / 2) / count);
    out[3 * block + 2] = static_cast<std::uint8_t>((sums[source.red] + count / 2) / count);
  }
}

void BlockAverager::CopyAsBgr(const std::uint8_t* row, std::uint8_t* bgr) const {
  const ChannelSource source = SourceOf(layout_);
  for (int x = 0; x < width_; ++x, row += bytes_per_pixel_, bgr += 3) {
    bgr[0] = row[source.blue];
    bgr[1] = row[source.green];
    bgr[2] = row[source.red];
  }
}

void BlockAverager::WriteBlockRow(int y) {
  const int block_row = y / reduction_;
  const int rows = y - block_row * reduction_ + 1;
  const ChannelSource source = SourceOf(layout_);
  const std::uint32_t* sums = column_sums_.data();
  switch (bytes_per_pixel_) {
    case 1:
      WriteMeans<1>(sums, width_, reduction_, rows, source, reduced_, block_row);
      break;
    case 2:
      WriteMeans<2>(sums, width_, reduction_, rows, source, reduced_, block_row);
      break;
    case 4:
      WriteMeans<4>(sums, width_, reduction_, rows, source, reduced_, block_row);
      break;
    default:
      WriteMeans<3>(sums, width_, reduction_, rows, source, reduced_, block_row);
  }
  std::fill(column_sums_.begin(), column_sums_.end(), 0u);
}

}  // namespace placerec
