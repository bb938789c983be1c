#include "core/places/descriptor_codes.h"

#include <random>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace placerec {
namespace {

constexpr int kLanes = 64;

#if defined(__x86_64__)
bool HasAvx512Vbmi() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512vbmi");
  return has;
}

// Lane l of the result is bin first[l] (resp. second[l]) of the 128-byte row:
// vpermt2b indexes the two 64-byte halves as one table of 128.
__attribute__((target("avx512f,avx512bw,avx512vbmi"))) void AppendVbmi(
    const cv::Mat& descriptors, const std::uint8_t* first, const std::uint8_t* second, int codes_per_row,
    int code_bits, std::vector<std::uint32_t>& codes) {
  const __m512i first_bins = _mm512_loadu_si512(first);
  const __m512i second_bins = _mm512_loadu_si512(second);
  const std::uint64_t code_mask = (std::uint64_t{1} << code_bits) - 1;
  for (int r = 0; r < descriptors.rows; ++r) {
    const std::uint8_t* d = descriptors.ptr<std::uint8_t>(r);
    const __m512i low = _mm512_loadu_si512(d);
    const __m512i high = _mm512_loadu_si512(d + kLanes);
    const __m512i a = _mm512_permutex2var_epi8(low, first_bins, high);
    const __m512i b = _mm512_permutex2var_epi8(low, second_bins, high);
    const std::uint64_t bits = _mm512_cmpgt_epu8_mask(a, b);
    for (int k = 0; k < codes_per_row; ++k) {
      const auto code = static_cast<std::uint32_t>((bits >> (k * code_bits)) & code_mask);
      codes.push_back(static_cast<std::uint32_t>(k << 24) | code);
    }
  }
}
#endif

}  // namespace

DescriptorCoder::DescriptorCoder(int codes_per_descriptor, int code_bits) : code_bits_(code_bits) {
  // Fixed seed: the codes, and so the index's answers, are the same in every process.
  std::mt19937 rng(20090);
  std::uniform_int_distribution<int> bin(0, 127);
  bit_pairs_.resize(static_cast<std::size_t>(codes_per_descriptor));
  for (auto& pairs : bit_pairs_) {
    for (int b = 0; b < code_bits; ++b) {
      std::uint8_t i = static_cast<std::uint8_t>(bin(rng));
      std::uint8_t j = static_cast<std::uint8_t>(bin(rng));
      while (j == i) j = static_cast<std::uint8_t>(bin(rng));
      pairs.push_back({i, j});
    }
  }
  // Unused lanes compare bin 0 with itself: never a 1 bit.
  fits_lanes_ = codes_per_descriptor * code_bits <= kLanes;
  if (!fits_lanes_) return;
  for (int k = 0; k < codes_per_descriptor; ++k) {
    for (int b = 0; b < code_bits; ++b) {
      const std::size_t lane = static_cast<std::size_t>(k * code_bits + (code_bits - 1 - b));
      first_bins_[lane] = bit_pairs_[static_cast<std::size_t>(k)][static_cast<std::size_t>(b)][0];
      second_bins_[lane] = bit_pairs_[static_cast<std::size_t>(k)][static_cast<std::size_t>(b)][1];
    }
  }
}

void DescriptorCoder::AppendPortable(const cv::Mat& descriptors, std::vector<std::uint32_t>& codes) const {
  for (int r = 0; r < descriptors.rows; ++r) {
    const std::uint8_t* d = descriptors.ptr<std::uint8_t>(r);
    for (std::size_t k = 0; k < bit_pairs_.size(); ++k) {
      std::uint32_t code = 0;
      for (const auto& [i, j] : bit_pairs_[k]) code = (code << 1) | (d[i] > d[j] ? 1u : 0u);
      codes.push_back(static_cast<std::uint32_t>(k << 24) | code);
    }
  }
}

void DescriptorCoder::Append(const cv::Mat& descriptors, std::vector<std::uint32_t>& codes) const {
  codes.reserve(codes.size() + static_cast<std::size_t>(descriptors.rows) * bit_pairs_.size());
#if defined(__x86_64__)
  if (fits_lanes_ && HasAvx512Vbmi()) {
    AppendVbmi(descriptors, first_bins_.data(), second_bins_.data(), static_cast<int>(bit_pairs_.size()), code_bits_,
               codes);
    return;
  }
#endif
  AppendPortable(descriptors, codes);
}

}  // namespace placerec
