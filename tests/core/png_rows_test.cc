// core/png_rows.h and its libdeflate fast path (core/png_deflate.h): a PNG
// decoded a row at a time gives OpenCV's pixels at reduction 1 and the block
// averages below, whichever path takes it; corrupt data is refused with
// libpng's reason. The PNGs OpenCV's encoder cannot write (each of the five
// filters alone, a palette, Adam7 interlacing) are written with libpng.
#include "core/png_rows.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/image_decode.h"
#include "core/png_deflate.h"

namespace placerec {
namespace {

using Bytes = std::vector<std::uint8_t>;
using ::testing::HasSubstr;

cv::Mat Noise(int width, int height, int type) {
  cv::Mat image(height, width, type);
  cv::RNG rng(7);
  rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(type == CV_16UC3 ? 65536 : 256));
  return image;
}

Bytes Png(const cv::Mat& image) {
  Bytes bytes;
  EXPECT_TRUE(cv::imencode(".png", image, bytes));
  return bytes;
}

cv::Mat OpenCvDecode(const Bytes& png) { return cv::imdecode(png, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION); }

void AppendBytes(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<Bytes*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}

// An 8-bit RGB PNG of `rgb` through libpng's writer, interlaced
// (PNG_INTERLACE_ADAM7) or not, its rows filtered as `filters` allows
// (PNG_FILTER_NONE ... PNG_FILTER_PAETH, or PNG_ALL_FILTERS to choose).
Bytes LibpngPng(const cv::Mat& rgb, int interlace, int filters = PNG_ALL_FILTERS) {
  Bytes out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_set_write_fn(png, &out, AppendBytes, nullptr);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, filters);
  png_set_IHDR(png, info, static_cast<png_uint_32>(rgb.cols), static_cast<png_uint_32>(rgb.rows), 8,
               PNG_COLOR_TYPE_RGB, interlace, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  std::vector<png_bytep> rows(static_cast<std::size_t>(rgb.rows));
  for (int y = 0; y < rgb.rows; ++y) rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(rgb.ptr(y));
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

// A gradient with noise: every filter leaves residuals of both signs.
cv::Mat Textured(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(x * 2), static_cast<std::uint8_t>(y * 3),
                                            static_cast<std::uint8_t>((x * y) % 251));
    }
  }
  cv::Mat noise(image.size(), CV_8UC3);
  cv::randu(noise, 0, 40);
  return image + noise;
}

// A 4-colour palette PNG (2 bits an index), which OpenCV's encoder never writes.
Bytes PalettePng(int width, int height) {
  Bytes out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_set_write_fn(png, &out, AppendBytes, nullptr);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 2,
               PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_color palette[4] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {40, 80, 120}};
  png_set_PLTE(png, info, palette, 4);
  png_write_info(png, info);
  std::vector<png_byte> row(static_cast<std::size_t>((width + 3) / 4));
  for (int y = 0; y < height; ++y) {
    std::fill(row.begin(), row.end(), 0);
    for (int x = 0; x < width; ++x) row[static_cast<std::size_t>(x / 4)] |= ((x + y) % 4) << (6 - 2 * (x % 4));
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

TEST(PngDeflateTest, EachFilterAloneGivesOpenCvsPixels) {
  const cv::Mat rgb = Textured(97, 61);
  for (const int filter : {PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP, PNG_FILTER_AVG, PNG_FILTER_PAETH}) {
    const Bytes png = LibpngPng(rgb, PNG_INTERLACE_NONE, filter);
    const std::optional<cv::Mat> fast = DecodePngWithLibdeflate(png, 1);
    ASSERT_TRUE(fast.has_value()) << "filter " << filter;
    EXPECT_EQ(cv::norm(*fast, OpenCvDecode(png), cv::NORM_INF), 0.0) << "filter " << filter;
  }
}

TEST(PngDeflateTest, TakesOnlyEightBitNonInterlacedPngsAndLeavesDamageToLibpng) {
  EXPECT_TRUE(DecodePngWithLibdeflate(Png(Noise(40, 30, CV_8UC3)), 2).has_value());
  cv::Mat gray;
  cv::cvtColor(Noise(40, 30, CV_8UC3), gray, cv::COLOR_BGR2GRAY);
  EXPECT_TRUE(DecodePngWithLibdeflate(Png(gray), 1).has_value());
  EXPECT_FALSE(DecodePngWithLibdeflate(Png(Noise(40, 30, CV_16UC3)), 1).has_value()) << "16-bit";
  EXPECT_FALSE(DecodePngWithLibdeflate(PalettePng(40, 30), 1).has_value()) << "palette";
  EXPECT_FALSE(DecodePngWithLibdeflate(LibpngPng(Noise(40, 30, CV_8UC3), PNG_INTERLACE_ADAM7), 1).has_value()) << "interlaced";
  Bytes flipped = Png(Noise(64, 48, CV_8UC3));
  flipped[flipped.size() / 2] ^= 0x55;
  EXPECT_FALSE(DecodePngWithLibdeflate(flipped, 1).has_value()) << "a CRC mismatch";
  Bytes extra = LibpngPng(Textured(20, 20), PNG_INTERLACE_NONE);
  EXPECT_FALSE(DecodePngWithLibdeflate(Bytes(extra.begin(), extra.end() - 13), 1).has_value()) << "no IEND";
}

TEST(PngRowsTest, ReductionOneGivesOpenCvsPixelsForEveryKindOfPng) {
  const cv::Mat bgr = Noise(101, 67, CV_8UC3);
  cv::Mat gray, bgra;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  for (const auto& [name, image] : {std::pair{"8-bit BGR", bgr}, std::pair{"gray", gray},
                                    std::pair{"with alpha", bgra}, std::pair{"16-bit", Noise(53, 41, CV_16UC3)}}) {
    const Bytes png = Png(image);
    const Result<cv::Mat> rows = DecodePngRows(png, 1);
    ASSERT_TRUE(rows.ok()) << name << ": " << rows.status().ToString();
    const cv::Mat expected = OpenCvDecode(png);
    ASSERT_EQ(rows->size(), expected.size()) << name;
    EXPECT_EQ(rows->type(), CV_8UC3) << name;
    EXPECT_EQ(cv::norm(*rows, expected, cv::NORM_INF), 0.0) << name;
  }
}

TEST(PngRowsTest, APalettePngGivesOpenCvsPixels) {
  const Bytes png = PalettePng(37, 29);
  const Result<cv::Mat> rows = DecodePngRows(png, 1);
  ASSERT_TRUE(rows.ok()) << rows.status().ToString();
  const cv::Mat expected = OpenCvDecode(png);
  ASSERT_EQ(rows->size(), expected.size());
  EXPECT_EQ(cv::norm(*rows, expected, cv::NORM_INF), 0.0);
  EXPECT_EQ(rows->at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255)) << "index 0 is red, in BGR";
}

TEST(PngRowsTest, AReductionAveragesEachBlockAndKeepsThePartialEdgeBlocks) {
  const cv::Mat image = Noise(96, 64, CV_8UC3);
  const Result<cv::Mat> reduced = DecodePngRows(Png(image), 4);
  ASSERT_TRUE(reduced.ok()) << reduced.status().ToString();
  cv::Mat expected;
  cv::resize(image, expected, cv::Size(24, 16), 0, 0, cv::INTER_AREA);  // an exact box filter at 1/4
  EXPECT_LE(cv::norm(*reduced, expected, cv::NORM_INF), 1.0) << "the block means, rounded";

  const Result<cv::Mat> ragged = DecodePngRows(Png(Noise(99, 65, CV_8UC3)), 4);
  ASSERT_TRUE(ragged.ok()) << ragged.status().ToString();
  EXPECT_EQ(ragged->size(), cv::Size(25, 17)) << "ceil(99 / 4) x ceil(65 / 4)";
  const cv::Mat solid(65, 99, CV_8UC3, cv::Scalar(10, 200, 77));
  const Result<cv::Mat> edges = DecodePngRows(Png(solid), 4);
  ASSERT_TRUE(edges.ok());
  EXPECT_EQ(cv::norm(*edges, cv::Mat(17, 25, CV_8UC3, cv::Scalar(10, 200, 77)), cv::NORM_INF), 0.0)
      << "an edge block is the mean of the pixels it has";
}

TEST(PngRowsTest, CorruptDataIsRefusedWithLibpngsReason) {
  Bytes png = Png(Noise(64, 48, CV_8UC3));
  Bytes flipped = png;
  flipped[png.size() / 2] ^= 0x55;  // inside IDAT: its CRC no longer matches
  const Result<cv::Mat> image = DecodePngRows(flipped, 2);
  ASSERT_FALSE(image.ok());
  EXPECT_EQ(image.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(image.status().message(), HasSubstr("could not decode the PNG image: "));

  const Bytes cut(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(png.size() / 2));
  EXPECT_EQ(DecodePngRows(cut, 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodePngRows(png, 0).status().code(), StatusCode::kInvalidArgument) << "reduction 0";
  EXPECT_EQ(DecodePngRows(Bytes(png.begin(), png.begin() + 5), 1).status().code(), StatusCode::kInvalidArgument)
      << "shorter than the signature";
  EXPECT_EQ(DecodePngRows(Bytes(), 1).status().code(), StatusCode::kInvalidArgument) << "no bytes";
}

TEST(PngRowsTest, AnInterlacedPngIsDecodedWholeAndThenReduced) {
  cv::Mat rgb;
  cv::cvtColor(Noise(200, 120, CV_8UC3), rgb, cv::COLOR_BGR2RGB);
  const Bytes png = LibpngPng(rgb, PNG_INTERLACE_ADAM7);
  ASSERT_TRUE(IsInterlacedPng(png));
  EXPECT_FALSE(IsInterlacedPng(Png(rgb)));
  EXPECT_FALSE(DecodePngRows(png, 1).ok()) << "rows cannot be read one at a time";

  const Result<cv::Mat> whole = DecodeImage(png, ImageLimits{});
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(cv::norm(*whole, OpenCvDecode(png), cv::NORM_INF), 0.0);
  const Result<cv::Mat> reduced = DecodeImageReduced(png, ImageLimits{}, 50, 524'288);
  ASSERT_TRUE(reduced.ok()) << reduced.status().ToString();
  EXPECT_EQ(reduced->size(), cv::Size(50, 30)) << "reduction 4, as a PNG read by rows would be";
}

}  // namespace
}  // namespace placerec
