// DescriptorCoder: the dispatched codes (AVX-512 VBMI where the CPU has it
// and the bits fit 64 lanes) equal the portable loop's, for every shape the
// options allow, on continuous and non-continuous matrices; each code is
// tagged with its slot.
#include "core/places/descriptor_codes.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace placerec {
namespace {

cv::Mat RandomDescriptors(int rows, std::mt19937& rng) {
  cv::Mat d(rows, 128, CV_8U);
  std::uniform_int_distribution<int> value(0, 255);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 128; ++c) d.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(value(rng) % (c % 7 == 0 ? 4 : 256));
  }
  return d;
}

TEST(DescriptorCoder, DispatchedEqualsPortableForEveryShape) {
  std::mt19937 rng(5);
  const int shapes[][2] = {{4, 12}, {1, 4}, {5, 12}, {16, 4}, {2, 24}, {6, 12}, {16, 24}};
  for (const auto& [codes_per_descriptor, bits] : shapes) {
    const DescriptorCoder coder(codes_per_descriptor, bits);
    const cv::Mat d = RandomDescriptors(37, rng);
    std::vector<std::uint32_t> fast;
    std::vector<std::uint32_t> portable;
    coder.Append(d, fast);
    coder.AppendPortable(d, portable);
    ASSERT_EQ(fast.size(), static_cast<std::size_t>(37 * codes_per_descriptor));
    EXPECT_EQ(fast, portable) << codes_per_descriptor << " x " << bits;
    for (std::size_t n = 0; n < fast.size(); ++n) {
      EXPECT_EQ(fast[n] >> 24, n % static_cast<std::size_t>(codes_per_descriptor));
      EXPECT_LT(fast[n] & 0xffffff, 1u << bits);
    }
  }
}

TEST(DescriptorCoder, NonContinuousRowsAndAppending) {
  std::mt19937 rng(6);
  const cv::Mat wide = RandomDescriptors(20, rng);
  cv::Mat padded(20, 256, CV_8U, cv::Scalar(9));
  wide.copyTo(padded.colRange(64, 192));
  const cv::Mat view = padded.colRange(64, 192);
  ASSERT_FALSE(view.isContinuous());
  const DescriptorCoder coder(4, 12);
  std::vector<std::uint32_t> from_view = {7};  // appended after what is there
  std::vector<std::uint32_t> from_copy = {7};
  coder.Append(view, from_view);
  coder.AppendPortable(wide, from_copy);
  EXPECT_EQ(from_view, from_copy);
}

TEST(DescriptorCoder, CodesDependOnTheBinOrderOnly) {
  std::mt19937 rng(7);
  const DescriptorCoder coder(4, 12);
  const cv::Mat half = RandomDescriptors(10, rng) / 2;  // 0..127
  const cv::Mat lifted = half + 100;                      // 100..227: every pair of bins in the same order
  std::vector<std::uint32_t> a;
  std::vector<std::uint32_t> b;
  coder.Append(half, a);
  coder.Append(lifted, b);
  EXPECT_EQ(a, b);
  std::vector<std::uint32_t> all_equal;
  coder.Append(cv::Mat(3, 128, CV_8U, cv::Scalar(50)), all_equal);
  for (const std::uint32_t code : all_equal) EXPECT_EQ(code & 0xffffff, 0u);  // no bin above another: all bits 0
}

}  // namespace
}  // namespace placerec
