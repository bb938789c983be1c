#include "core/image_decode.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/test_data.h"

namespace placerec {
namespace {

using Bytes = std::vector<std::uint8_t>;
using ::testing::HasSubstr;

// A smooth colour gradient: JPEG keeps it close, so pixel checks are meaningful.
cv::Mat MakeTestImage(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(x * 255 / width),
                                            static_cast<std::uint8_t>(y * 255 / height),
                                            static_cast<std::uint8_t>(128));
    }
  }
  return image;
}

Bytes Encode(const cv::Mat& image, const std::string& extension) {
  Bytes bytes;
  EXPECT_TRUE(cv::imencode(extension, image, bytes));
  return bytes;
}

Bytes Jpeg(int width = 64, int height = 48) { return Encode(MakeTestImage(width, height), ".jpg"); }
Bytes Png(int width = 64, int height = 48) { return Encode(MakeTestImage(width, height), ".png"); }

Bytes FromText(std::string_view text) { return Bytes(text.begin(), text.end()); }

void Append(Bytes& bytes, std::initializer_list<std::uint8_t> more) {
  bytes.insert(bytes.end(), more.begin(), more.end());
}

void AppendBigEndian32(Bytes& bytes, std::uint32_t value) {
  Append(bytes, {static_cast<std::uint8_t>(value >> 24), static_cast<std::uint8_t>(value >> 16),
                 static_cast<std::uint8_t>(value >> 8), static_cast<std::uint8_t>(value)});
}

// Signature + IHDR + IEND with zero CRCs: enough for the header reader, never
// decodable, so a size refusal proves the check ran before decoding.
Bytes HandBuiltPng(std::uint32_t width, std::uint32_t height) {
  Bytes png = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A};
  AppendBigEndian32(png, 13);
  Append(png, {'I', 'H', 'D', 'R'});
  AppendBigEndian32(png, width);
  AppendBigEndian32(png, height);
  Append(png, {8, 2, 0, 0, 0});  // 8-bit RGB, deflate, adaptive filter, no interlace
  AppendBigEndian32(png, 0);     // CRC
  AppendBigEndian32(png, 0);
  Append(png, {'I', 'E', 'N', 'D'});
  AppendBigEndian32(png, 0);
  return png;
}

// Offset of the first 0xFF `marker` pair, for patching encoder output.
std::size_t FindMarker(const Bytes& bytes, std::uint8_t marker) {
  for (std::size_t i = 0; i + 1 < bytes.size(); ++i) {
    if (bytes[i] == 0xFF && bytes[i + 1] == marker) return i;
  }
  ADD_FAILURE() << "marker not found";
  return 0;
}

void ExpectInvalid(const Status& status, std::string_view expected_substring) {
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << status.ToString();
  EXPECT_THAT(status.message(), HasSubstr(std::string(expected_substring)));
}

void ExpectDecodeRefused(const Bytes& bytes, std::string_view expected_substring,
                         const ImageLimits& limits = ImageLimits()) {
  const Result<cv::Mat> image = DecodeImage(bytes, limits);
  ASSERT_FALSE(image.ok());
  ExpectInvalid(image.status(), expected_substring);
}

// --- Successful decoding ----------------------------------------------------

TEST(DecodeImageTest, DecodesJpegToDeclaredSizeAndNearlyTheSamePixels) {
  const cv::Mat original = MakeTestImage(64, 48);
  const Result<cv::Mat> image = DecodeImage(Encode(original, ".jpg"), ImageLimits());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->cols, 64);
  EXPECT_EQ(image->rows, 48);
  EXPECT_EQ(image->type(), CV_8UC3);
  // Default quality 95 on a smooth gradient: only small rounding differences.
  EXPECT_LT(cv::norm(*image, original, cv::NORM_L1) / static_cast<double>(original.total() * 3),
            2.0);
}

TEST(DecodeImageTest, DecodesPngExactly) {
  const cv::Mat original = MakeTestImage(64, 48);
  const Result<cv::Mat> image = DecodeImage(Encode(original, ".png"), ImageLimits());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  ASSERT_EQ(image->size(), original.size());
  ASSERT_EQ(image->type(), CV_8UC3);
  EXPECT_EQ(cv::norm(*image, original, cv::NORM_INF), 0.0);
}

TEST(DecodeImageTest, DecodesGrayPngToThreeChannels) {
  cv::Mat gray;
  cv::extractChannel(MakeTestImage(32, 20), gray, 0);
  const Result<cv::Mat> image = DecodeImage(Encode(gray, ".png"), ImageLimits());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->type(), CV_8UC3);
  EXPECT_EQ(image->size(), cv::Size(32, 20));
}

TEST(DecodeImageTest, AcceptsZeroPaddingAfterJpegEoi) {
  Bytes jpeg = Jpeg();
  Append(jpeg, {0, 0, 0, 0});
  const Result<cv::Mat> image = DecodeImage(jpeg, ImageLimits());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->size(), cv::Size(64, 48));
}

// Orientation 6 would make imdecode(IMREAD_COLOR) return 48x64; the decoder
// keeps the stored orientation so the declared-size check holds.
TEST(DecodeImageTest, IgnoresExifOrientation) {
  Bytes jpeg = Jpeg(64, 48);
  const Bytes exif_segment = {0xFF, 0xE1, 0, 34, 'E', 'x', 'i', 'f', 0, 0,
                              'M', 'M', 0, 42, 0, 0, 0, 8,  // big-endian TIFF, IFD at 8
                              0, 1,                         // one entry
                              0x01, 0x12, 0, 3, 0, 0, 0, 1, 0, 6, 0, 0,  // Orientation = 6
                              0, 0, 0, 0};                  // no next IFD
  jpeg.insert(jpeg.begin() + 2, exif_segment.begin(), exif_segment.end());
  const Result<cv::Mat> image = DecodeImage(jpeg, ImageLimits());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->size(), cv::Size(64, 48));
}

TEST(DecodeImageTest, DecodesStrechaPhotoAt768x512) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<std::string> paths = testing::StrechaImages("strecha-768/castle-P30");
  ASSERT_FALSE(paths.empty()) << "no castle-P30 images under the data root";
  const Bytes bytes = testing::ReadFileBytes(paths.front());
  ASSERT_FALSE(bytes.empty()) << paths.front();

  const Result<ImageHeader> header = ReadImageHeader(bytes);
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->format, ImageFormat::kJpeg);

  const Result<cv::Mat> image = DecodeImage(bytes, ImageLimits());
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  EXPECT_EQ(image->cols, 768);
  EXPECT_EQ(image->rows, 512);
  EXPECT_EQ(image->type(), CV_8UC3);
}

// --- Header reading ---------------------------------------------------------

TEST(ReadImageHeaderTest, ReadsJpegSize) {
  const Result<ImageHeader> header = ReadImageHeader(Jpeg(70, 33));
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->format, ImageFormat::kJpeg);
  EXPECT_EQ(header->width, 70);
  EXPECT_EQ(header->height, 33);
}

TEST(ReadImageHeaderTest, ReadsPngSize) {
  const Result<ImageHeader> header = ReadImageHeader(Png(70, 33));
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->format, ImageFormat::kPng);
  EXPECT_EQ(header->width, 70);
  EXPECT_EQ(header->height, 33);
}

TEST(ReadImageHeaderTest, ReadsProgressiveJpegSize) {
  Bytes progressive;
  ASSERT_TRUE(cv::imencode(".jpg", MakeTestImage(40, 30), progressive,
                           {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  FindMarker(progressive, 0xC2);  // the encoder really wrote SOF2
  const Result<ImageHeader> header = ReadImageHeader(progressive);
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->width, 40);
  EXPECT_EQ(header->height, 30);
  EXPECT_TRUE(DecodeImage(progressive, ImageLimits()).ok());
}

TEST(ReadImageHeaderTest, SkipsFillBytesStandaloneMarkersAndDht) {
  // SOI, fill bytes, RST0, TEM, a DHT (0xC4, must not be taken for a SOF) and
  // a COM, then SOF0 declaring 20x10.
  const Bytes jpeg = {0xFF, 0xD8, 0xFF, 0xFF, 0xFF, 0xD0, 0xFF, 0x01,
                      0xFF, 0xC4, 0x00, 0x06, 0xC0, 0xC0, 0xC0, 0xC0,
                      0xFF, 0xFE, 0x00, 0x04, 'h', 'i',
                      0xFF, 0xC0, 0x00, 0x0B, 0x08, 0x00, 0x0A, 0x00, 0x14, 0x01, 0x01, 0x11, 0x00};
  const Result<ImageHeader> header = ReadImageHeader(jpeg);
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->width, 20);
  EXPECT_EQ(header->height, 10);
}

// --- Refusals ---------------------------------------------------------------

TEST(DecodeImageTest, RefusesEmptyBytes) {
  ExpectDecodeRefused({}, "image is 0 bytes");
  ASSERT_FALSE(ReadImageHeader({}).ok());
  ExpectInvalid(ReadImageHeader({}).status(), "image is 0 bytes");
}

TEST(DecodeImageTest, RefusesText) {
  ExpectDecodeRefused(FromText("hello world"), "neither JPEG nor PNG");
}

TEST(DecodeImageTest, RefusesOtherFormatsByName) {
  ExpectDecodeRefused(FromText("GIF89a\x01\x00\x01\x00"), "image is GIF");
  ExpectDecodeRefused(Encode(MakeTestImage(32, 32), ".bmp"), "image is BMP");
  ExpectDecodeRefused(Encode(MakeTestImage(32, 32), ".tiff"), "image is TIFF");
  ExpectDecodeRefused(Bytes{'M', 'M', 0, 42, 0, 0, 0, 8}, "image is TIFF");
}

TEST(DecodeImageTest, RefusesTruncatedJpeg) {
  const Bytes jpeg = Jpeg();
  const Bytes half(jpeg.begin(), jpeg.begin() + static_cast<std::ptrdiff_t>(jpeg.size() / 2));
  ExpectDecodeRefused(half, "truncated JPEG");
}

TEST(DecodeImageTest, RefusesJpegWithTrailingGarbage) {
  Bytes jpeg = Jpeg();
  Append(jpeg, {'x', 'y'});
  ExpectDecodeRefused(jpeg, "truncated JPEG");
}

TEST(ReadImageHeaderTest, RefusesJpegCutInsideTheHeader) {
  const Bytes jpeg = Jpeg();
  const std::size_t sof = FindMarker(jpeg, 0xC0);
  for (const std::size_t length : {std::size_t{3}, std::size_t{5}, sof + 1,
                                   sof + 3, sof + 8}) {
    const Bytes cut(jpeg.begin(), jpeg.begin() + static_cast<std::ptrdiff_t>(length));
    const Result<ImageHeader> header = ReadImageHeader(cut);
    ASSERT_FALSE(header.ok()) << "cut at " << length;
    ExpectInvalid(header.status(), "truncated JPEG");
  }
}

TEST(DecodeImageTest, RefusesTruncatedPng) {
  const Bytes png = Png();
  const Bytes half(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(png.size() / 2));
  ExpectDecodeRefused(half, "truncated PNG");
  const Bytes header_only(png.begin(), png.begin() + 20);
  ExpectDecodeRefused(header_only, "truncated PNG");
}

// IEND present but the image data cut: libpng itself must refuse it.
TEST(DecodeImageTest, RefusesPngWithCorruptBody) {
  const Bytes png = Png();
  Bytes cut(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(png.size() / 2));
  cut.insert(cut.end(), png.end() - 12, png.end());
  ExpectDecodeRefused(cut, "could not decode");
}

TEST(DecodeImageTest, RefusesPngBelowMinSide) {
  ExpectDecodeRefused(Encode(cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)), ".png"),
                      "declared size 1x1 is below the minimum of 16 per side");
}

TEST(DecodeImageTest, RefusesHugePngBeforeDecoding) {
  const Bytes png = HandBuiltPng(100000, 100000);
  const Result<ImageHeader> header = ReadImageHeader(png);
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->width, 100000);
  EXPECT_EQ(header->height, 100000);
  ExpectDecodeRefused(png, "declared size 100000x100000 exceeds the limit of 8192 per side");
}

TEST(DecodeImageTest, RefusesJpegWhoseSofDeclares65535Square) {
  Bytes jpeg = Jpeg();
  const std::size_t sof = FindMarker(jpeg, 0xC0);
  std::fill(jpeg.begin() + static_cast<std::ptrdiff_t>(sof + 5),
            jpeg.begin() + static_cast<std::ptrdiff_t>(sof + 9), std::uint8_t{0xFF});
  const Result<ImageHeader> header = ReadImageHeader(jpeg);
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  EXPECT_EQ(header->width, 65535);
  EXPECT_EQ(header->height, 65535);
  ExpectDecodeRefused(jpeg, "declared size 65535x65535 exceeds the limit of 8192 per side");
}

TEST(DecodeImageTest, RefusesTooManyPixels) {
  ImageLimits limits;
  limits.max_pixels = 1000;
  ExpectDecodeRefused(Png(64, 48), "declared size 64x48 is 3072 pixels, over the limit of 1000",
                      limits);
}

TEST(DecodeImageTest, RefusesBytesOverMaxBytes) {
  const Bytes jpeg = Jpeg();
  ImageLimits limits;
  limits.max_bytes = jpeg.size() - 1;
  ExpectDecodeRefused(jpeg, "image is " + std::to_string(jpeg.size()) +
                                " bytes, over the limit of " + std::to_string(jpeg.size() - 1),
                      limits);
  limits.max_bytes = jpeg.size();
  EXPECT_TRUE(DecodeImage(jpeg, limits).ok());
}

TEST(ReadImageHeaderTest, RefusesJpegWithoutSof) {
  // Only a comment, then EOI.
  const Bytes eoi_first = {0xFF, 0xD8, 0xFF, 0xFE, 0x00, 0x04, 'h', 'i', 0xFF, 0xD9};
  ExpectInvalid(ReadImageHeader(eoi_first).status(), "EOI marker before any SOF");
  // A real JPEG whose SOF0 is relabelled as a comment: the walk reaches SOS.
  Bytes jpeg = Jpeg();
  jpeg[FindMarker(jpeg, 0xC0) + 1] = 0xFE;
  ExpectInvalid(ReadImageHeader(jpeg).status(), "SOS marker before any SOF");
  ExpectDecodeRefused(jpeg, "SOS marker before any SOF");
  // Segments that simply run out.
  const Bytes no_more = {0xFF, 0xD8, 0xFF, 0xFE, 0x00, 0x04, 'h', 'i'};
  ExpectInvalid(ReadImageHeader(no_more).status(), "truncated JPEG: no SOF marker found");
}

TEST(ReadImageHeaderTest, RefusesMalformedJpegSegments) {
  ExpectInvalid(ReadImageHeader(Bytes{0xFF, 0xD8, 0xFF, 0xFE, 0x00, 0x01, 0x00}).status(),
                "has length 1 (minimum 2)");
  ExpectInvalid(ReadImageHeader(Bytes{0xFF, 0xD8, 0xFF, 0xFE, 0x00, 0x40, 0x00}).status(),
                "truncated JPEG: segment 0xFE needs 64 bytes, only 3 remain");
  ExpectInvalid(ReadImageHeader(Bytes{0xFF, 0xD8, 0xFF, 0x00, 0x00}).status(), "stuffed 0xFF00");
  ExpectInvalid(ReadImageHeader(Bytes{0xFF, 0xD8, 0xFF, 0xD8, 0x12, 0x34}).status(),
                "expected a marker at byte 4, found 0x12");
  // SOF segment too short to hold the size.
  ExpectInvalid(ReadImageHeader(Bytes{0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x04, 0x08, 0x00}).status(),
                "SOF segment is 4 bytes");
}

TEST(ReadImageHeaderTest, RefusesJpegZeroDimension) {
  Bytes jpeg = Jpeg();
  const std::size_t sof = FindMarker(jpeg, 0xC0);
  jpeg[sof + 5] = 0;  // height, high byte
  jpeg[sof + 6] = 0;  // height, low byte
  ExpectInvalid(ReadImageHeader(jpeg).status(), "JPEG SOF declares a zero dimension (64x0)");
}

TEST(ReadImageHeaderTest, RefusesBadPngIhdr) {
  ExpectInvalid(ReadImageHeader(HandBuiltPng(0, 10)).status(), "invalid width of 0");
  ExpectInvalid(ReadImageHeader(HandBuiltPng(10, 0)).status(), "invalid height of 0");
  ExpectInvalid(ReadImageHeader(HandBuiltPng(0x80000000u, 10)).status(),
                "invalid width of 2147483648");
  Bytes wrong_chunk = HandBuiltPng(10, 10);
  wrong_chunk[12] = 'g';  // "gHDR"
  ExpectInvalid(ReadImageHeader(wrong_chunk).status(), "first chunk is not a 13-byte IHDR");
  Bytes wrong_length = HandBuiltPng(10, 10);
  wrong_length[11] = 12;
  ExpectInvalid(ReadImageHeader(wrong_length).status(), "first chunk is not a 13-byte IHDR");
}

// --- Reduced decoding -------------------------------------------------------

ImageHeader HeaderOf(ImageFormat format, int width, int height) {
  ImageHeader header;
  header.format = format;
  header.width = width;
  header.height = height;
  return header;
}

TEST(BoundedSizeTest, WithinBothBoundsAspectKept) {
  EXPECT_EQ(BoundedSize({768, 512}, 1024, 524'288, 16), cv::Size(768, 512)) << "the shared photos: unchanged";
  EXPECT_EQ(BoundedSize({8192, 2929}, 1024, 524'288, 16), cv::Size(1024, 366)) << "the side binds";
  EXPECT_EQ(BoundedSize({4898, 4898}, 1024, 524'288, 16), cv::Size(724, 724)) << "the area binds";
  EXPECT_EQ(BoundedSize({3000, 1000}, 1024, 524'288, 16), cv::Size(1024, 341)) << "rounded down";
  EXPECT_EQ(BoundedSize({8192, 16}, 1024, 524'288, 16), cv::Size(1024, 16)) << "min side kept";
  EXPECT_EQ(BoundedSize({8192, 2929}, 0, 524'288, 16), cv::Size(8192, 2929)) << "0: no bound";
}

TEST(DecodeReductionTest, TheLargestThatStillCoversTheTarget) {
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kJpeg, 8192, 2929), {1024, 366}), 8);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kJpeg, 4898, 4898), {724, 724}), 4);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kJpeg, 2048, 1536), {1024, 768}), 2);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kJpeg, 2045, 1536), {1024, 768}), 1);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kJpeg, 768, 512), {768, 512}), 1);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kJpeg, 8192, 40), {1024, 16}), 2) << "the shorter side too";
}

TEST(DecodeReductionTest, APngTakesAnyWholeReduction) {
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kPng, 8192, 2929), {1024, 366}), 8);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kPng, 2898, 2898), {724, 724}), 4) << "2898 / 724 = 4.003";
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kPng, 2100, 1001), {512, 244}), 4);
  EXPECT_EQ(DecodeReduction(HeaderOf(ImageFormat::kPng, 768, 512), {768, 512}), 1);
}

TEST(DecodeImageReducedTest, ALargeJpegComesOutAtTheReducedSizeAndLooksTheSame) {
  const cv::Mat original = MakeTestImage(2100, 1001);
  const Bytes bytes = Encode(original, ".jpg");
  const Result<cv::Mat> reduced = DecodeImageReduced(bytes, ImageLimits{}, 1024, 524'288);
  ASSERT_TRUE(reduced.ok()) << reduced.status().ToString();
  EXPECT_EQ(reduced->size(), cv::Size(1050, 501)) << "ceil(2100 / 2) x ceil(1001 / 2)";
  EXPECT_EQ(reduced->type(), CV_8UC3);
  cv::Mat expected;
  cv::resize(original, expected, reduced->size(), 0, 0, cv::INTER_AREA);
  EXPECT_LT(cv::norm(*reduced, expected, cv::NORM_INF), 24.0);
}

TEST(DecodeImageReducedTest, ALargePngComesOutReducedByRowsAndASmallJpegWhole) {
  const cv::Mat original = MakeTestImage(2100, 1001);
  const Result<cv::Mat> png = DecodeImageReduced(Encode(original, ".png"), ImageLimits{}, 512, 524'288);
  ASSERT_TRUE(png.ok()) << png.status().ToString();
  EXPECT_EQ(png->size(), cv::Size(525, 251)) << "ceil(2100 / 4) x ceil(1001 / 4)";
  cv::Mat expected;
  cv::resize(original, expected, png->size(), 0, 0, cv::INTER_AREA);
  EXPECT_LT(cv::norm(*png, expected, cv::NORM_INF), 8.0) << "the ragged edge aside, the same means";
  const Result<cv::Mat> jpeg = DecodeImageReduced(Jpeg(700, 500), ImageLimits{}, 512, 524'288);
  ASSERT_TRUE(jpeg.ok()) << jpeg.status().ToString();
  EXPECT_EQ(jpeg->size(), cv::Size(700, 500));
}

TEST(DecodeImageReducedTest, KeepsEveryCheckOfDecodeImage) {
  Bytes truncated = Jpeg(2100, 1001);
  truncated.resize(truncated.size() / 2);
  const Result<cv::Mat> image = DecodeImageReduced(truncated, ImageLimits{}, 1024, 524'288);
  ExpectInvalid(image.status(), "truncated JPEG");
  ImageLimits small;
  small.max_side = 2000;
  ExpectInvalid(DecodeImageReduced(Jpeg(2100, 1001), small, 1024, 524'288).status(), "exceeds the limit of 2000");
}

// --- Limits -----------------------------------------------------------------

TEST(FullDecodeLimitTest, APngOrProgressiveJpegAboveItIsRefusedABaselineJpegIsNot) {
  ImageLimits limits;
  limits.max_full_decode_pixels = 100 * 100;
  const cv::Mat image = MakeTestImage(120, 100);
  Bytes progressive;
  ASSERT_TRUE(cv::imencode(".jpg", image, progressive, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  const Result<ImageHeader> header = ReadImageHeader(progressive);
  ASSERT_TRUE(header.ok());
  EXPECT_TRUE(header->progressive);
  EXPECT_TRUE(DecodedAtFullCost(*header));
  ExpectDecodeRefused(progressive, "declared size 120x100 is 12000 pixels, over the limit of 10000 for a progressive JPEG",
                      limits);
  ExpectDecodeRefused(Encode(image, ".png"), "over the limit of 10000 for a PNG", limits);
  const Bytes baseline = Encode(image, ".jpg");
  EXPECT_FALSE(ReadImageHeader(baseline)->progressive);
  EXPECT_TRUE(DecodeImage(baseline, limits).ok()) << "a baseline JPEG is decoded at a reduced scale";
  EXPECT_TRUE(DecodeImage(Encode(MakeTestImage(100, 100), ".png"), limits).ok()) << "at the limit";
}

TEST(ImageLimitsTest, DefaultsAreValid) { EXPECT_TRUE(ImageLimits().Validate().ok()); }

TEST(ImageLimitsTest, RefusesOutOfRangeFields) {
  const auto refused = [](void (*change)(ImageLimits&), std::string_view expected) {
    ImageLimits limits;
    change(limits);
    ExpectInvalid(limits.Validate(), expected);
  };
  refused([](ImageLimits& l) { l.max_bytes = 0; }, "max_bytes must be positive");
  refused([](ImageLimits& l) { l.max_bytes = std::size_t{1} << 31; }, "largest buffer");
  refused([](ImageLimits& l) { l.max_side = 0; }, "max_side must be positive");
  refused([](ImageLimits& l) { l.min_side = -1; }, "min_side must be positive");
  refused([](ImageLimits& l) { l.max_pixels = 0; }, "max_pixels must be positive");
  refused([](ImageLimits& l) { l.min_side = 9000; }, "min_side 9000 exceeds max_side 8192");
  refused([](ImageLimits& l) { l.max_pixels = 255; }, "below min_side squared");
  refused([](ImageLimits& l) { l.max_full_decode_pixels = 0; }, "max_full_decode_pixels must be positive");
  refused([](ImageLimits& l) { l.max_full_decode_pixels = 255; }, "max_full_decode_pixels 255 is below min_side squared");
}

TEST(ImageLimitsTest, DecodeRefusesInvalidLimits) {
  ImageLimits limits;
  limits.min_side = 0;
  ExpectDecodeRefused(Jpeg(), "invalid image limits: min_side must be positive", limits);
}

}  // namespace
}  // namespace placerec
