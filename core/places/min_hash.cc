#include "core/places/min_hash.h"

#include <algorithm>
#include <limits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace placerec {
namespace {

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;
constexpr std::uint64_t kMix1 = 0xbf58476d1ce4e5b9ULL;
constexpr std::uint64_t kMix2 = 0x94d049bb133111ebULL;

// SplitMix64's finaliser: a good 64-bit mixing function for MinHash.
std::uint64_t Mix(std::uint64_t x) {
  x += kGolden;
  x = (x ^ (x >> 30)) * kMix1;
  x = (x ^ (x >> 27)) * kMix2;
  return x ^ (x >> 31);
}

MinHashSketch TopBits(const std::array<std::uint64_t, kMinHashSize>& lowest) {
  MinHashSketch sketch;
  for (int k = 0; k < kMinHashSize; ++k) {
    sketch[static_cast<std::size_t>(k)] = static_cast<std::uint16_t>(lowest[static_cast<std::size_t>(k)] >> 48);
  }
  return sketch;
}

#if defined(__x86_64__)
// Mix() on 8 lanes: the same additions, shifts, xors and wrapping 64-bit
// multiplications (vpmullq keeps the low 64 bits, as C++ does). The
// zero-masked forms with every lane selected are the plain instructions;
// GCC 12's plain intrinsics read an undefined source register and warn.
constexpr __mmask8 kAllLanes = 0xff;

__attribute__((target("avx512f,avx512dq"))) inline __m512i ShiftRight(__m512i x, unsigned bits) {
  return _mm512_maskz_srli_epi64(kAllLanes, x, bits);
}

__attribute__((target("avx512f,avx512dq"))) inline __m512i Mix8(__m512i x) {
  x = _mm512_add_epi64(x, _mm512_set1_epi64(static_cast<long long>(kGolden)));
  x = _mm512_mullo_epi64(_mm512_xor_si512(x, ShiftRight(x, 30)), _mm512_set1_epi64(static_cast<long long>(kMix1)));
  x = _mm512_mullo_epi64(_mm512_xor_si512(x, ShiftRight(x, 27)), _mm512_set1_epi64(static_cast<long long>(kMix2)));
  return _mm512_xor_si512(x, ShiftRight(x, 31));
}

__attribute__((target("avx512f,avx512dq"))) MinHashSketch MinHashAvx512(std::span<const std::uint32_t> codes,
                                                                          const MinHashSeeds& seeds) {
  constexpr int kLanes = 8;
  constexpr int kVectors = kMinHashSize / kLanes;
  __m512i seed[kVectors];
  __m512i lowest[kVectors];
  for (int v = 0; v < kVectors; ++v) {
    seed[v] = _mm512_loadu_si512(seeds.data() + v * kLanes);
    lowest[v] = _mm512_set1_epi64(-1);
  }
  for (const std::uint32_t code : codes) {
    const __m512i c = _mm512_set1_epi64(static_cast<long long>(code));
    for (int v = 0; v < kVectors; ++v) lowest[v] = _mm512_maskz_min_epu64(kAllLanes, lowest[v], Mix8(_mm512_xor_si512(c, seed[v])));
  }
  std::array<std::uint64_t, kMinHashSize> out;
  for (int v = 0; v < kVectors; ++v) _mm512_storeu_si512(out.data() + v * kLanes, lowest[v]);
  return TopBits(out);
}

bool HasAvx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return has;
}
#endif

}  // namespace

MinHashSketch MinHashPortable(std::span<const std::uint32_t> codes, const MinHashSeeds& seeds) {
  std::array<std::uint64_t, kMinHashSize> lowest;
  lowest.fill(std::numeric_limits<std::uint64_t>::max());
  for (const std::uint32_t code : codes) {
    for (std::size_t k = 0; k < lowest.size(); ++k) lowest[k] = std::min(lowest[k], Mix(code ^ seeds[k]));
  }
  return TopBits(lowest);
}

MinHashSketch MinHash(std::span<const std::uint32_t> codes, const MinHashSeeds& seeds) {
#if defined(__x86_64__)
  if (HasAvx512()) return MinHashAvx512(codes, seeds);
#endif
  return MinHashPortable(codes, seeds);
}

}  // namespace placerec
