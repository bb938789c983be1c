#include "core/png_deflate.h"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <memory>
#include <string_view>
#include <vector>

#include "core/block_averager.h"

namespace placerec {
namespace {

using Bytes = std::span<const std::uint8_t>;

constexpr std::size_t kSignatureBytes = 8;
constexpr std::size_t kChunkOverhead = 12;  // length, type, CRC
constexpr std::size_t kIhdrBytes = 13;
constexpr std::array<std::uint8_t, kSignatureBytes> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
// The most inflated bytes this path holds at once (8.4 Mpx RGBA is 34 MB);
// larger frames, which the image limits refuse anyway, go to libpng's rows.
constexpr std::uint64_t kMaxInflatedBytes = std::uint64_t{1} << 28;

std::uint32_t BigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

struct Layout {
  int width = 0;
  int height = 0;
  PixelLayout pixels = PixelLayout::kRgb;
};

// PNG colour types 0 (gray), 2 (RGB), 4 (gray and alpha), 6 (RGBA); not 3 (a palette).
std::optional<PixelLayout> PixelLayoutOfColorType(std::uint8_t color) {
  constexpr std::array<std::optional<PixelLayout>, 7> kLayouts = {
      PixelLayout::kGray, std::nullopt, PixelLayout::kRgb, std::nullopt, PixelLayout::kGrayAlpha, std::nullopt,
      PixelLayout::kRgba};
  return color < kLayouts.size() ? kLayouts[color] : std::nullopt;
}

// What the fast path takes: bit depth 8, colour type 0, 2, 4 or 6,
// compression, filter method 0, no interlacing.
std::optional<Layout> LayoutOf(const std::uint8_t* ihdr) {
  const std::uint32_t width = BigEndian32(ihdr), height = BigEndian32(ihdr + 4);
  const std::uint8_t depth = ihdr[8], color = ihdr[9];
  if (depth != 8 || ihdr[10] != 0 || ihdr[11] != 0 || ihdr[12] != 0) return std::nullopt;
  if (width == 0 || height == 0) return std::nullopt;
  std::optional<PixelLayout> pixels = PixelLayoutOfColorType(color);
  if (!pixels) return std::nullopt;
  const std::uint64_t inflated =
      (std::uint64_t{width} * static_cast<std::uint64_t>(BytesPerPixel(*pixels)) + 1) * std::uint64_t{height};
  if (width > 0x7FFFFFFFu || height > 0x7FFFFFFFu || inflated > kMaxInflatedBytes) return std::nullopt;
  return Layout{static_cast<int>(width), static_cast<int>(height), *pixels};
}

bool IsType(const std::uint8_t* type, std::string_view name) {
  return std::equal(name.begin(), name.end(), type, [](char c, std::uint8_t b) { return static_cast<std::uint8_t>(c) == b; });
}

// The chunks, each CRC checked: IHDR first, the IDAT chunks consecutive and
// their data concatenated, IEND last; ancillary chunks skipped, any other
// critical one (a PLTE included: a palette is not taken here) refused.
struct Chunks {
  Layout layout;
  std::vector<std::uint8_t> idat;
};

std::optional<Chunks> ReadChunks(Bytes png) {
  if (png.size() < kSignatureBytes || !std::equal(kSignature.begin(), kSignature.end(), png.begin())) {
    return std::nullopt;
  }
  Chunks chunks;
  std::size_t pos = kSignatureBytes;
  bool header_seen = false, idat_ended = false;
  while (png.size() - pos >= kChunkOverhead) {
    const std::uint32_t length = BigEndian32(&png[pos]);
    if (length > png.size() - pos - kChunkOverhead) return std::nullopt;
    const std::uint8_t* type = &png[pos + 4];
    const std::uint8_t* data = type + 4;
    if (libdeflate_crc32(0, type, length + 4) != BigEndian32(data + length)) return std::nullopt;
    pos += kChunkOverhead + length;
    if (!header_seen) {
      if (!IsType(type, "IHDR") || length != kIhdrBytes) return std::nullopt;
      const std::optional<Layout> layout = LayoutOf(data);
      if (!layout) return std::nullopt;
      chunks.layout = *layout;
      header_seen = true;
    } else if (IsType(type, "IDAT")) {
      if (idat_ended) return std::nullopt;
      chunks.idat.insert(chunks.idat.end(), data, data + length);
    } else if (IsType(type, "IEND")) {
      return pos == png.size() && !chunks.idat.empty() ? std::optional(std::move(chunks)) : std::nullopt;
    } else {
      idat_ended = !chunks.idat.empty();
      if ((type[0] & 0x20) == 0) return std::nullopt;  // critical: PLTE, or one this reader does not know
    }
  }
  return std::nullopt;
}

// PNG's Paeth predictor of a byte from its left (a), upper (b) and upper-left (c) neighbours.
std::uint8_t Paeth(int a, int b, int c) {
  const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
  return static_cast<std::uint8_t>(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// Undoes one row's filter in place (PNG spec 9.2) for pixels of Bpp bytes;
// `previous` is the unfiltered row above, zeros for the first. The pixel to
// the left is carried in registers (`left`): read back from the row just
// written, each byte would wait on the store of the one before. False for
// an unknown filter.
template <int Bpp>
bool UnfilterPixels(std::uint8_t filter, std::uint8_t* row, const std::uint8_t* previous, std::size_t bytes) {
  std::array<std::uint8_t, Bpp> left{};
  std::array<std::uint8_t, Bpp> upper_left{};
  const auto each = [&](auto&& predict) {
    for (std::size_t i = 0; i < bytes; i += Bpp) {
      for (int b = 0; b < Bpp; ++b) {
        const std::uint8_t up = previous[i + b];
        left[b] = static_cast<std::uint8_t>(row[i + b] + predict(left[b], up, upper_left[b]));
        row[i + b] = left[b];
        upper_left[b] = up;
      }
    }
  };
  switch (filter) {
    case 0:
      return true;
    case 1:
      each([](int a, int, int) { return a; });
      return true;
    case 2:
      for (std::size_t i = 0; i < bytes; ++i) row[i] = static_cast<std::uint8_t>(row[i] + previous[i]);
      return true;
    case 3:
      each([](int a, int b, int) { return (a + b) >> 1; });
      return true;
    case 4:
      each([](int a, int b, int c) { return Paeth(a, b, c); });
      return true;
    default:
      return false;
  }
}

bool Unfilter(std::uint8_t filter, std::uint8_t* row, const std::uint8_t* previous, std::size_t bytes, int bpp) {
  switch (bpp) {
    case 1:
      return UnfilterPixels<1>(filter, row, previous, bytes);
    case 2:
      return UnfilterPixels<2>(filter, row, previous, bytes);
    case 4:
      return UnfilterPixels<4>(filter, row, previous, bytes);
    default:
      return UnfilterPixels<3>(filter, row, previous, bytes);
  }
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// The inflated rows, each its filter byte and then its pixels; left
// uninitialised before inflating, as libdeflate writes every byte or fails.
using InflatedRows = std::unique_ptr<std::uint8_t[]>;

InflatedRows Inflate(const std::vector<std::uint8_t>& idat, std::size_t expected) {
  const std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> decompressor(libdeflate_alloc_decompressor());
  if (!decompressor) return nullptr;
  InflatedRows rows = std::make_unique_for_overwrite<std::uint8_t[]>(expected);
  std::size_t written = 0;
  const libdeflate_result result =
      libdeflate_zlib_decompress(decompressor.get(), idat.data(), idat.size(), rows.get(), expected, &written);
  return result == LIBDEFLATE_SUCCESS && written == expected ? std::move(rows) : nullptr;
}

}  // namespace

std::optional<cv::Mat> DecodePngWithLibdeflate(Bytes png, int reduction) {
  std::optional<Chunks> chunks = ReadChunks(png);
  if (!chunks) return std::nullopt;
  const Layout& layout = chunks->layout;
  const int bpp = BytesPerPixel(layout.pixels);
  const std::size_t stride = static_cast<std::size_t>(layout.width) * static_cast<std::size_t>(bpp);
  const InflatedRows rows = Inflate(chunks->idat, (stride + 1) * static_cast<std::size_t>(layout.height));
  if (!rows) return std::nullopt;
  chunks->idat = {};
  const std::vector<std::uint8_t> zeros(stride, 0);
  BlockAverager averager(layout.width, layout.height, reduction, layout.pixels);
  const std::uint8_t* previous = zeros.data();
  for (int y = 0; y < layout.height; ++y) {
    std::uint8_t* line = rows.get() + static_cast<std::size_t>(y) * (stride + 1);
    if (!Unfilter(line[0], line + 1, previous, stride, bpp)) return std::nullopt;
    previous = line + 1;
    averager.AddRow(y, line + 1);
  }
  return averager.reduced();
}

}  // namespace placerec
