#include "core/image_decode.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/png_rows.h"

namespace placerec {
namespace {

using Bytes = std::span<const std::uint8_t>;

constexpr std::array<std::uint8_t, 3> kJpegMagic = {0xFF, 0xD8, 0xFF};
constexpr std::array<std::uint8_t, 8> kPngMagic = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A};

// PNG: the 8-byte signature, then IHDR as length(4) type(4) data(13) crc(4).
constexpr std::size_t kPngIhdrDataLength = 13;
constexpr std::size_t kPngHeaderBytes = 8 + 4 + 4 + kPngIhdrDataLength + 4;
// IEND is length 0, type "IEND", then its CRC: 12 bytes that end every PNG.
constexpr std::array<std::uint8_t, 8> kPngIendStart = {0, 0, 0, 0, 'I', 'E', 'N', 'D'};
constexpr std::size_t kPngIendBytes = 12;
// PNG forbids dimensions above 2^31-1 so that they fit a signed 32-bit int.
constexpr std::uint32_t kPngMaxDimension = 0x7FFFFFFFu;

bool StartsWith(Bytes bytes, std::span<const std::uint8_t> prefix) {
  return bytes.size() >= prefix.size() && std::equal(prefix.begin(), prefix.end(), bytes.begin());
}

bool StartsWithText(Bytes bytes, std::string_view prefix) {
  return bytes.size() >= prefix.size() &&
         std::equal(prefix.begin(), prefix.end(), bytes.begin(),
                    [](char c, std::uint8_t b) { return static_cast<std::uint8_t>(c) == b; });
}

std::uint16_t ReadBigEndian16(Bytes bytes, std::size_t pos) {
  return static_cast<std::uint16_t>((bytes[pos] << 8) | bytes[pos + 1]);
}

std::uint32_t ReadBigEndian32(Bytes bytes, std::size_t pos) {
  return (std::uint32_t{bytes[pos]} << 24) | (std::uint32_t{bytes[pos + 1]} << 16) |
         (std::uint32_t{bytes[pos + 2]} << 8) | std::uint32_t{bytes[pos + 3]};
}

// Names a few formats clients commonly send by mistake, so the refusal says
// what was received rather than only what was expected.
std::optional<std::string_view> KnownOtherFormat(Bytes bytes) {
  if (StartsWithText(bytes, "GIF87a") || StartsWithText(bytes, "GIF89a")) return "GIF";
  if (StartsWithText(bytes, "BM")) return "BMP";
  if (StartsWithText(bytes, std::string_view("II*\0", 4)) ||
      StartsWithText(bytes, std::string_view("MM\0*", 4))) {
    return "TIFF";
  }
  if (StartsWithText(bytes, "RIFF") && bytes.size() >= 12 &&
      StartsWithText(bytes.subspan(8), "WEBP")) {
    return "WebP";
  }
  return std::nullopt;
}

Status UnknownFormatError(Bytes bytes) {
  if (const auto other = KnownOtherFormat(bytes)) {
    return InvalidArgumentError("image is " + std::string(*other) +
                                ", but only JPEG and PNG are accepted");
  }
  return InvalidArgumentError("image is neither JPEG nor PNG (unrecognised magic bytes)");
}

// --- JPEG -------------------------------------------------------------------

// SOF0-3, 5-7, 9-11, 13-15 carry the frame size. 0xC4 (DHT), 0xC8 (JPG, reserved)
// and 0xCC (DAC) share the 0xCn range but are not frame headers.
bool IsStartOfFrame(std::uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// Markers with no length field after them: TEM, RST0-7 and SOI.
bool IsStandaloneMarker(std::uint8_t marker) {
  return marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8);
}

std::string HexByte(std::uint8_t value) {
  constexpr std::string_view kDigits = "0123456789ABCDEF";
  return {'0', 'x', kDigits[value >> 4], kDigits[value & 0xF]};
}

// SOF2, 6, 10 and 14: progressive DCT (Huffman or arithmetic, sequential or differential).
bool IsProgressiveFrame(std::uint8_t marker) {
  return marker == 0xC2 || marker == 0xC6 || marker == 0xCA || marker == 0xCE;
}

// Reads height and width from the SOF segment whose length field is at `pos`.
// SOF layout after the marker: length(2) precision(1) height(2) width(2) components(1).
Result<ImageHeader> ReadJpegFrameHeader(Bytes bytes, std::size_t pos, std::uint16_t length, std::uint8_t marker) {
  constexpr std::uint16_t kMinSofLength = 8;
  if (length < kMinSofLength) {
    return InvalidArgumentError("malformed JPEG: SOF segment is " + std::to_string(length) +
                                " bytes, shorter than the 8 it needs");
  }
  ImageHeader header;
  header.format = ImageFormat::kJpeg;
  header.height = ReadBigEndian16(bytes, pos + 3);
  header.width = ReadBigEndian16(bytes, pos + 5);
  header.progressive = IsProgressiveFrame(marker);
  // A zero height means "given later by a DNL marker", which libjpeg does not
  // support; a zero width is simply invalid.
  if (header.width == 0 || header.height == 0) {
    return InvalidArgumentError("JPEG SOF declares a zero dimension (" +
                                std::to_string(header.width) + "x" +
                                std::to_string(header.height) + ")");
  }
  return header;
}

// Walks the marker segments after SOI until the first SOF. Every read is
// bounds-checked: the bytes come straight from the network.
Result<ImageHeader> ReadJpegHeader(Bytes bytes) {
  std::size_t pos = 2;  // past SOI
  while (true) {
    if (pos >= bytes.size()) return InvalidArgumentError("truncated JPEG: no SOF marker found");
    if (bytes[pos] != 0xFF) {
      return InvalidArgumentError("malformed JPEG: expected a marker at byte " +
                                  std::to_string(pos) + ", found " + HexByte(bytes[pos]));
    }
    // Any number of 0xFF fill bytes may precede the marker code.
    while (pos < bytes.size() && bytes[pos] == 0xFF) ++pos;
    if (pos >= bytes.size()) return InvalidArgumentError("truncated JPEG: no SOF marker found");
    const std::uint8_t marker = bytes[pos++];
    if (marker == 0x00) {
      return InvalidArgumentError("malformed JPEG: stuffed 0xFF00 outside entropy-coded data");
    }
    if (IsStandaloneMarker(marker)) continue;
    if (marker == 0xD9 || marker == 0xDA) {
      // EOI or SOS before any SOF: there is no frame header to read.
      return InvalidArgumentError("malformed JPEG: " +
                                  std::string(marker == 0xD9 ? "EOI" : "SOS") +
                                  " marker before any SOF marker");
    }
    if (bytes.size() - pos < 2) {
      return InvalidArgumentError("truncated JPEG: segment " + HexByte(marker) +
                                  " has no length field");
    }
    const std::uint16_t length = ReadBigEndian16(bytes, pos);
    if (length < 2) {
      return InvalidArgumentError("malformed JPEG: segment " + HexByte(marker) +
                                  " has length " + std::to_string(length) + " (minimum 2)");
    }
    if (bytes.size() - pos < length) {
      return InvalidArgumentError("truncated JPEG: segment " + HexByte(marker) + " needs " +
                                  std::to_string(length) + " bytes, only " +
                                  std::to_string(bytes.size() - pos) + " remain");
    }
    if (IsStartOfFrame(marker)) return ReadJpegFrameHeader(bytes, pos, length, marker);
    pos += length;
  }
}

// libjpeg decodes a truncated body with only a warning, filling the rest with
// gray, so truncation is caught here instead: a whole JPEG ends with EOI.
// Zero bytes after EOI are tolerated because some encoders pad to a block size.
bool EndsWithJpegEoi(Bytes bytes) {
  std::size_t end = bytes.size();
  while (end > 0 && bytes[end - 1] == 0x00) --end;
  return end >= 4 && bytes[end - 2] == 0xFF && bytes[end - 1] == 0xD9;
}

// --- PNG --------------------------------------------------------------------

Result<int> ReadPngDimension(Bytes bytes, std::size_t pos, const char* name) {
  const std::uint32_t value = ReadBigEndian32(bytes, pos);
  if (value == 0 || value > kPngMaxDimension) {
    return InvalidArgumentError("PNG IHDR declares an invalid " + std::string(name) + " of " +
                                std::to_string(value));
  }
  return static_cast<int>(value);
}

Result<ImageHeader> ReadPngHeader(Bytes bytes) {
  if (bytes.size() < kPngHeaderBytes) {
    return InvalidArgumentError("truncated PNG: " + std::to_string(bytes.size()) +
                                " bytes, too short for the IHDR chunk");
  }
  const std::uint32_t length = ReadBigEndian32(bytes, 8);
  if (!StartsWithText(bytes.subspan(12), "IHDR") || length != kPngIhdrDataLength) {
    return InvalidArgumentError("malformed PNG: the first chunk is not a 13-byte IHDR");
  }
  const Result<int> width = ReadPngDimension(bytes, 16, "width");
  if (!width.ok()) return width.status();
  const Result<int> height = ReadPngDimension(bytes, 20, "height");
  if (!height.ok()) return height.status();
  ImageHeader header;
  header.format = ImageFormat::kPng;
  header.width = *width;
  header.height = *height;
  return header;
}

// libpng reports most truncations itself, but a stream cut exactly between
// chunks can still decode; a whole PNG always ends with the IEND chunk.
bool EndsWithPngIend(Bytes bytes) {
  return bytes.size() >= kPngHeaderBytes + kPngIendBytes &&
         StartsWith(bytes.last(kPngIendBytes), kPngIendStart);
}

// --- Decoding ---------------------------------------------------------------

std::string SizeText(const ImageHeader& header) {
  return std::to_string(header.width) + "x" + std::to_string(header.height);
}

Status CheckComplete(Bytes bytes, ImageFormat format) {
  if (format == ImageFormat::kJpeg && !EndsWithJpegEoi(bytes)) {
    return InvalidArgumentError("truncated JPEG: the data does not end with an EOI marker");
  }
  if (format == ImageFormat::kPng && !EndsWithPngIend(bytes)) {
    return InvalidArgumentError("truncated PNG: the data does not end with an IEND chunk");
  }
  return Status::Ok();
}

const char* FormatName(ImageFormat format) {
  return format == ImageFormat::kJpeg ? "JPEG" : "PNG";
}

// IMREAD_COLOR alone would apply the EXIF orientation, transposing every
// rotated phone photo away from its declared size (which the caller checks);
// the pixels are returned as stored instead. The IMREAD_REDUCED_COLOR_* flags
// make libjpeg scale in its inverse DCT (OpenCV decodes other formats whole
// and resizes, so they are used for JPEG only).
int ImreadFlags(int reduction) {
  const int color = reduction == 8   ? cv::IMREAD_REDUCED_COLOR_8
                    : reduction == 4 ? cv::IMREAD_REDUCED_COLOR_4
                    : reduction == 2 ? cv::IMREAD_REDUCED_COLOR_2
                                     : cv::IMREAD_COLOR;
  return color | cv::IMREAD_IGNORE_ORIENTATION;
}

int DivideRoundingUp(int value, int divisor) { return (value + divisor - 1) / divisor; }

// OpenCV may throw (for example on allocation failure inside a decoder), and an
// exception must not escape into the gRPC handler.
Result<cv::Mat> DecodeWithOpenCv(Bytes bytes, ImageFormat format, int reduction) {
  // A header over the caller's bytes: imdecode only reads them, and copying a
  // multi-megabyte buffer per request would be wasted. Size fits int: Validate()
  // caps max_bytes at INT_MAX.
  const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8U,
                        const_cast<std::uint8_t*>(bytes.data()));
  cv::Mat image;
  try {
    image = cv::imdecode(encoded, ImreadFlags(reduction));
  } catch (const cv::Exception& e) {
    return InvalidArgumentError("could not decode the " + std::string(FormatName(format)) +
                                " image: " + e.what());
  }
  if (image.empty()) {
    return InvalidArgumentError("could not decode the " + std::string(FormatName(format)) +
                                " image (corrupt data)");
  }
  return image;
}

// A PNG row by row at 1/reduction; an interlaced one (Adam7 scatters each
// row over seven passes) whole through OpenCV, then brought to the same size.
Result<cv::Mat> DecodePng(Bytes bytes, int reduction) {
  if (!IsInterlacedPng(bytes)) return DecodePngRows(bytes, reduction);
  Result<cv::Mat> whole = DecodeWithOpenCv(bytes, ImageFormat::kPng, 1);
  if (!whole.ok() || reduction == 1) return whole;
  cv::Mat reduced;
  try {
    cv::resize(*whole, reduced,
               cv::Size(DivideRoundingUp(whole->cols, reduction), DivideRoundingUp(whole->rows, reduction)), 0, 0,
               cv::INTER_AREA);
  } catch (const cv::Exception& e) {
    return InternalError(std::string("could not reduce the interlaced PNG: ") + e.what());
  }
  return reduced;
}

// What CheckAndDecode aims at: no reduction, or the bound of the analysis.
struct DecodeTarget {
  int max_side = 0;  // 0: decode at full size
  std::int64_t max_pixels = 0;
};

// The checks of DecodeImage, then a decode at 1/reduction (JPEG only).
Result<cv::Mat> CheckAndDecode(Bytes bytes, const ImageLimits& limits, DecodeTarget target) {
  if (Status valid = limits.Validate(); !valid.ok()) {
    return InvalidArgumentError("invalid image limits: " + valid.message());
  }
  if (bytes.size() > limits.max_bytes) {
    return InvalidArgumentError("image is " + std::to_string(bytes.size()) +
                                " bytes, over the limit of " + std::to_string(limits.max_bytes));
  }
  const Result<ImageHeader> header = ReadImageHeader(bytes);
  if (!header.ok()) return header.status();
  if (Status size = CheckDeclaredSize(*header, limits); !size.ok()) return size;
  if (Status complete = CheckComplete(bytes, header->format); !complete.ok()) return complete;

  const int reduction =
      target.max_side <= 0
          ? 1
          : DecodeReduction(*header, BoundedSize(cv::Size(header->width, header->height), target.max_side,
                                                 target.max_pixels, limits.min_side));
  Result<cv::Mat> image = header->format == ImageFormat::kPng ? DecodePng(bytes, reduction)
                                                               : DecodeWithOpenCv(bytes, header->format, reduction);
  if (!image.ok()) return image;
  if (image->cols != DivideRoundingUp(header->width, reduction) ||
      image->rows != DivideRoundingUp(header->height, reduction)) {
    return InvalidArgumentError("decoded size " + std::to_string(image->cols) + "x" +
                                std::to_string(image->rows) + " differs from the declared " +
                                SizeText(*header) +
                                (reduction > 1 ? " reduced 1/" + std::to_string(reduction) : ""));
  }
  return image;
}

}  // namespace

Status ImageLimits::Validate() const {
  if (max_bytes == 0) return InvalidArgumentError("max_bytes must be positive");
  // The bytes are wrapped in a cv::Mat, whose column count is an int.
  if (max_bytes > static_cast<std::size_t>(INT_MAX)) {
    return InvalidArgumentError("max_bytes " + std::to_string(max_bytes) +
                                " exceeds the largest buffer OpenCV accepts (" +
                                std::to_string(INT_MAX) + ")");
  }
  if (max_side <= 0) return InvalidArgumentError("max_side must be positive");
  if (min_side <= 0) return InvalidArgumentError("min_side must be positive");
  if (max_pixels <= 0) return InvalidArgumentError("max_pixels must be positive");
  if (max_full_decode_pixels <= 0) return InvalidArgumentError("max_full_decode_pixels must be positive");
  if (min_side > max_side) {
    return InvalidArgumentError("min_side " + std::to_string(min_side) + " exceeds max_side " +
                                std::to_string(max_side));
  }
  // Otherwise no image could pass: the smallest accepted one is min_side^2.
  for (const auto& [name, pixels] : {std::pair{"max_pixels", max_pixels},
                                      std::pair{"max_full_decode_pixels", max_full_decode_pixels}}) {
    if (std::int64_t{min_side} * min_side > pixels) {
      return InvalidArgumentError(std::string(name) + " " + std::to_string(pixels) + " is below min_side squared (" +
                                  std::to_string(min_side) + "^2)");
    }
  }
  return Status::Ok();
}

Status CheckDeclaredSize(const ImageHeader& header, const ImageLimits& limits) {
  if (header.width > limits.max_side || header.height > limits.max_side) {
    return InvalidArgumentError("declared size " + SizeText(header) + " exceeds the limit of " +
                                std::to_string(limits.max_side) + " per side");
  }
  if (header.width < limits.min_side || header.height < limits.min_side) {
    return InvalidArgumentError("declared size " + SizeText(header) + " is below the minimum of " +
                                std::to_string(limits.min_side) + " per side");
  }
  const std::int64_t pixels = std::int64_t{header.width} * header.height;
  if (pixels > limits.max_pixels) {
    return InvalidArgumentError("declared size " + SizeText(header) + " is " +
                                std::to_string(pixels) + " pixels, over the limit of " +
                                std::to_string(limits.max_pixels));
  }
  if (DecodedAtFullCost(header) && pixels > limits.max_full_decode_pixels) {
    return InvalidArgumentError("declared size " + SizeText(header) + " is " + std::to_string(pixels) +
                                " pixels, over the limit of " + std::to_string(limits.max_full_decode_pixels) +
                                " for a " + (header.format == ImageFormat::kPng ? "PNG" : "progressive JPEG") +
                                ", which costs its full size to decode (a baseline JPEG may have " +
                                std::to_string(limits.max_pixels) + ")");
  }
  return Status::Ok();
}

bool DecodedAtFullCost(const ImageHeader& header) {
  return header.format == ImageFormat::kPng || header.progressive;
}

Result<ImageHeader> ReadImageHeader(Bytes bytes) {
  if (bytes.empty()) return InvalidArgumentError("image is 0 bytes");
  if (StartsWith(bytes, kJpegMagic)) return ReadJpegHeader(bytes);
  if (StartsWith(bytes, kPngMagic)) return ReadPngHeader(bytes);
  return UnknownFormatError(bytes);
}

Result<cv::Mat> DecodeImage(Bytes bytes, const ImageLimits& limits) {
  return CheckAndDecode(bytes, limits, DecodeTarget{});
}

cv::Size BoundedSize(cv::Size full, int max_side, std::int64_t max_pixels, int min_side) {
  if (max_side <= 0 || max_pixels <= 0 || full.empty()) return full;
  const double area = static_cast<double>(full.width) * full.height;
  const double scale = std::min({1.0, static_cast<double>(max_side) / std::max(full.width, full.height),
                                 std::sqrt(static_cast<double>(max_pixels) / area)});
  if (scale >= 1.0) return full;
  // Rounded down (with a margin for 1024 / 3000 * 3000 = 1023.99...) so that both bounds hold.
  const auto side = [&](int length) {
    return std::max(std::min(length, min_side), static_cast<int>(length * scale + 1e-6));
  };
  return cv::Size(side(full.width), side(full.height));
}

int DecodeReduction(const ImageHeader& header, cv::Size target) {
  if (header.format == ImageFormat::kPng) {
    if (target.width <= 0 || target.height <= 0) return 1;
    return std::max(1, std::min(header.width / target.width, header.height / target.height));
  }
  for (const int reduction : {8, 4, 2}) {
    if (DivideRoundingUp(header.width, reduction) >= target.width &&
        DivideRoundingUp(header.height, reduction) >= target.height) {
      return reduction;
    }
  }
  return 1;
}

Result<cv::Mat> DecodeImageReduced(Bytes bytes, const ImageLimits& limits, int max_side, std::int64_t max_pixels) {
  return CheckAndDecode(bytes, limits, DecodeTarget{max_side, max_pixels});
}

}  // namespace placerec
