#include "core/png_rows.h"

#include <png.h>

#include <csetjmp>
#include <new>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "core/block_averager.h"
#include "core/png_deflate.h"

namespace placerec {
namespace {

constexpr int kChannels = 3;
// IHDR's interlace method byte: signature 8, length 4, type 4, then width,
// height, bit depth, colour type, compression, filter, interlace.
constexpr std::size_t kInterlaceByte = 8 + 4 + 4 + 12;
// libpng's own bound on the memory of one ancillary chunk (a compressed
// text or ICC profile), lower than its 8 MB default: nothing here reads them.
constexpr png_alloc_size_t kMaxChunkBytes = 1u << 20;

// Everything the libpng callbacks and the longjmp target touch. It lives in
// the caller's frame, so no C++ object with a destructor is ever jumped over.
struct PngRun {
  std::span<const std::uint8_t> bytes;
  std::size_t offset = 0;
  int reduction = 1;
  std::string error;
  cv::Mat image;  // the decoded (reduction 1) or reduced frame
  std::vector<std::uint8_t> row;
  std::optional<BlockAverager> averager;
};

void ReadBytes(png_structp png, png_bytep out, png_size_t length) {
  auto* run = static_cast<PngRun*>(png_get_io_ptr(png));
  if (run->bytes.size() - run->offset < length) png_error(png, "the data ends inside a chunk");
  std::memcpy(out, run->bytes.data() + run->offset, length);
  run->offset += length;
}

[[noreturn]] void RaiseError(png_structp png, png_const_charp message) {
  static_cast<PngRun*>(png_get_error_ptr(png))->error = message;
  png_longjmp(png, 1);
}

void IgnoreWarning(png_structp, png_const_charp) {}

// OpenCV's transforms for IMREAD_COLOR into 8-bit BGR (imgcodecs'
// PngDecoder::readData), so both decoders give the same pixels.
void SetBgrTransforms(png_structp png, png_infop info) {
  const int color_type = png_get_color_type(png, info);
  const int bit_depth = png_get_bit_depth(png, info);
  if (bit_depth == 16) png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) == 0 && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) != 0) {
    png_set_bgr(png);
  } else {
    png_set_gray_to_rgb(png);
  }
  png_read_update_info(png, info);
}

// Every libpng call that can raise an error runs here, below the setjmp;
// this frame holds only trivially destructible locals.
bool ReadRows(png_structp png, png_infop info, PngRun& run) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, &run, ReadBytes);
  png_read_info(png, info);
  if (png_get_interlace_type(png, info) != PNG_INTERLACE_NONE) png_error(png, "interlaced PNG: decode it whole");
  SetBgrTransforms(png, info);
  const int width = static_cast<int>(png_get_image_width(png, info));
  const int height = static_cast<int>(png_get_image_height(png, info));
  if (png_get_rowbytes(png, info) != static_cast<std::size_t>(width) * kChannels) {
    png_error(png, "unexpected row layout after the BGR transforms");
  }
  run.row.resize(static_cast<std::size_t>(width) * kChannels);
  run.averager.emplace(width, height, run.reduction, PixelLayout::kBgr);
  for (int y = 0; y < height; ++y) {
    png_read_row(png, run.row.data(), nullptr);
    run.averager->AddRow(y, run.row.data());
  }
  run.image = run.averager->reduced();
  png_read_end(png, nullptr);
  return true;
}

// png_struct and png_info, destroyed together.
class PngReader {
 public:
  explicit PngReader(PngRun& run)
      : png_(png_create_read_struct(PNG_LIBPNG_VER_STRING, &run, RaiseError, IgnoreWarning)),
        info_(png_ != nullptr ? png_create_info_struct(png_) : nullptr) {
    if (png_ == nullptr) return;
    png_set_chunk_malloc_max(png_, kMaxChunkBytes);
    // Each IDAT chunk's CRC-32 already catches corrupt data; zlib's Adler-32
    // of the inflated stream on top costs a tenth of a large PNG's decode.
    png_set_option(png_, PNG_IGNORE_ADLER32, PNG_OPTION_ON);
  }
  ~PngReader() { png_destroy_read_struct(&png_, info_ != nullptr ? &info_ : nullptr, nullptr); }
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;

  bool ok() const { return png_ != nullptr && info_ != nullptr; }
  png_structp png() { return png_; }
  png_infop info() { return info_; }

 private:
  png_structp png_;
  png_infop info_;
};

}  // namespace

bool IsInterlacedPng(std::span<const std::uint8_t> png) {
  return png.size() > kInterlaceByte && png[kInterlaceByte] != 0;
}

Result<cv::Mat> DecodePngRows(std::span<const std::uint8_t> png, int reduction) {
  if (reduction < 1 || reduction > BlockAverager::kMaxReduction) {
    return InvalidArgumentError("PNG reduction " + std::to_string(reduction) + " is outside [1, " +
                                std::to_string(BlockAverager::kMaxReduction) + "]");
  }
  // An allocation may fail (cv::Mat, the rows): no exception leaves here.
  try {
    if (std::optional<cv::Mat> fast = DecodePngWithLibdeflate(png, reduction)) return std::move(*fast);
    PngRun run;
    run.bytes = png;
    run.reduction = reduction;
    PngReader reader(run);
    if (!reader.ok()) return InternalError("libpng could not allocate its decoder");
    if (!ReadRows(reader.png(), reader.info(), run)) {
      return InvalidArgumentError("could not decode the PNG image: " + (run.error.empty() ? "corrupt data" : run.error));
    }
    return std::move(run.image);
  } catch (const std::bad_alloc&) {
    return InternalError("out of memory decoding the PNG image");
  } catch (const cv::Exception& e) {
    return InternalError(std::string("could not decode the PNG image: ") + e.what());
  }
}

}  // namespace placerec
