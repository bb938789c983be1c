// The short binary codes of SIFT descriptors that the landmark index's
// sketches hash (landmark_index.h): code k of a descriptor has one bit per
// pair of bins (i, j) of its pair set, 1 when bin i > bin j, the first pair
// the highest bit. The pair sets are drawn once from a fixed seed, so every
// process computes the same codes (a rebuild relies on it).
//
//   DescriptorCoder coder(4, 12);
//   std::vector<std::uint32_t> codes;
//   coder.Append(object.descriptors, codes);   // (k << 24) | code, k per row
//
// A rebuild codes every landmark's descriptors (12 million at 100,000
// scenes), so where all the bits of a descriptor fit in 64 byte lanes
// (codes x bits <= 64) and the CPU has AVX-512 VBMI, one permutation per
// side picks the bins and one compare gives every bit; the portable loop
// gives the same codes. Thread-safe after construction (const).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace placerec {

class DescriptorCoder {
 public:
  // codes_per_descriptor in [1, 16], code_bits in [1, 24] (checked by the options' Validate).
  DescriptorCoder(int codes_per_descriptor, int code_bits);

  // Appends (k << 24) | code_k for every row of `descriptors` (CV_8U, 128
  // columns) and every k, row by row.
  void Append(const cv::Mat& descriptors, std::vector<std::uint32_t>& codes) const;

  // The same with the portable loop only, for tests and benchmarks.
  void AppendPortable(const cv::Mat& descriptors, std::vector<std::uint32_t>& codes) const;

 private:
  int code_bits_;
  std::vector<std::vector<std::array<std::uint8_t, 2>>> bit_pairs_;  // per code: the bins each bit compares
  // The vector form: lane k * code_bits + (code_bits - 1 - b) holds pair b
  // of code k, so that the compare mask shifted by k * code_bits is code k.
  std::array<std::uint8_t, 64> first_bins_{};
  std::array<std::uint8_t, 64> second_bins_{};
  bool fits_lanes_ = false;
};

}  // namespace placerec
