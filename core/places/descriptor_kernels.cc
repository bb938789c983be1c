// The dot-product kernels behind descriptor_distance.h: the portable loop,
// and with x86 the AVX2 and AVX-512 VNNI register tiles (declared in
// descriptor_kernels.h).
#include "core/places/descriptor_kernels.h"

#include <algorithm>
#include <cstring>

#if PLACEREC_X86
#include <immintrin.h>
#endif

namespace placerec::distance_kernels {

// The baseline kernel.
void SquaredDistancesPortable(const std::int16_t* query, const std::int32_t* query_norms,
                              const std::int16_t* train, const std::int32_t* train_norms, int train_rows,
                              std::int32_t* out) {
  for (int j = 0; j < train_rows; ++j) {
    const std::int16_t* t = train + static_cast<std::ptrdiff_t>(j) * kDescriptorLength;
    for (int r = 0; r < kTile; ++r) {
      out[static_cast<std::ptrdiff_t>(r) * train_rows + j] =
          SquaredDistance(query + r * kDescriptorLength, query_norms[r], t, train_norms[j]);
    }
  }
}

#if PLACEREC_X86
// Eight 8-lane sums at once: result lane i = the sum of v[i]'s lanes.
__attribute__((target("avx2"), always_inline)) inline __m256i HorizontalSums8(const __m256i v[8]) {
  const __m256i s01 = _mm256_hadd_epi32(v[0], v[1]);
  const __m256i s23 = _mm256_hadd_epi32(v[2], v[3]);
  const __m256i s45 = _mm256_hadd_epi32(v[4], v[5]);
  const __m256i s67 = _mm256_hadd_epi32(v[6], v[7]);
  const __m256i s0123 = _mm256_hadd_epi32(s01, s23);
  const __m256i s4567 = _mm256_hadd_epi32(s45, s67);
  return _mm256_add_epi32(_mm256_permute2x128_si256(s0123, s4567, 0x20),
                          _mm256_permute2x128_si256(s0123, s4567, 0x31));
}

__attribute__((target("avx2"))) inline __m256i Load16(const std::int16_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// The dot products of four query rows with two train rows, lane 2r + c for
// query row r and train row c. A 4 x 2 register tile, 16 values a step, so
// every loaded vector feeds two or four multiply-adds. Named accumulators:
// an array of them, fully unrolled, made GCC spill every product.
__attribute__((target("avx2"), always_inline)) inline __m256i Dots4x2Avx2(const std::int16_t* const* query,
                                                                          const std::int16_t* t0,
                                                                          const std::int16_t* t1) {
  constexpr int kStep = 16;
  const std::int16_t* q0 = query[0];
  const std::int16_t* q1 = query[1];
  const std::int16_t* q2 = query[2];
  const std::int16_t* q3 = query[3];
  __m256i a00 = _mm256_setzero_si256(), a01 = a00, a10 = a00, a11 = a00;
  __m256i a20 = a00, a21 = a00, a30 = a00, a31 = a00;
#pragma GCC unroll 2
  for (int k = 0; k < kDescriptorLength; k += kStep) {
    const __m256i b0 = Load16(t0 + k);
    const __m256i b1 = Load16(t1 + k);
    __m256i a = Load16(q0 + k);
    a00 = _mm256_add_epi32(a00, _mm256_madd_epi16(a, b0));
    a01 = _mm256_add_epi32(a01, _mm256_madd_epi16(a, b1));
    a = Load16(q1 + k);
    a10 = _mm256_add_epi32(a10, _mm256_madd_epi16(a, b0));
    a11 = _mm256_add_epi32(a11, _mm256_madd_epi16(a, b1));
    a = Load16(q2 + k);
    a20 = _mm256_add_epi32(a20, _mm256_madd_epi16(a, b0));
    a21 = _mm256_add_epi32(a21, _mm256_madd_epi16(a, b1));
    a = Load16(q3 + k);
    a30 = _mm256_add_epi32(a30, _mm256_madd_epi16(a, b0));
    a31 = _mm256_add_epi32(a31, _mm256_madd_epi16(a, b1));
  }
  const __m256i acc[8] = {a00, a01, a10, a11, a20, a21, a30, a31};
  return HorizontalSums8(acc);
}

// Writes a 4 x 2 tile of dot products (lane 2r + c) into the distance
// rows as squared distances of train rows j and j + 1.
__attribute__((target("avx2"), always_inline)) inline void StoreSquared(__m256i tile, const std::int32_t* query_norms,
                                                                         const std::int32_t* train_norms, int j,
                                                                         int train_rows, std::int32_t* out) {
  alignas(32) std::int32_t dots[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(dots), tile);
  for (int r = 0; r < kTile; ++r) {
    std::int32_t* row_out = out + static_cast<std::ptrdiff_t>(r) * train_rows + j;
    row_out[0] = query_norms[r] + train_norms[j] - 2 * dots[2 * r];
    row_out[1] = query_norms[r] + train_norms[j + 1] - 2 * dots[2 * r + 1];
  }
}

__attribute__((target("avx2"))) void SquaredDistancesAvx2(const std::int16_t* query,
                                                           const std::int32_t* query_norms,
                                                           const std::int16_t* train,
                                                           const std::int32_t* train_norms, int train_rows,
                                                           std::int32_t* out) {
  const std::int16_t* const rows[kTile] = {query, query + kDescriptorLength, query + 2 * kDescriptorLength,
                                           query + 3 * kDescriptorLength};
  for (int j = 0; j < train_rows; j += 2) {
    const std::int16_t* t0 = train + static_cast<std::ptrdiff_t>(j) * kDescriptorLength;
    StoreSquared(Dots4x2Avx2(rows, t0, t0 + kDescriptorLength), query_norms, train_norms, j, train_rows, out);
  }
}

// The two nearest train rows of four query rows, two train rows at a time:
// lane 2r + c follows query row r over the train rows of parity c, so each
// lane sees its rows in increasing order and strict comparisons keep the
// lower row on ties; the two parities of each query row are merged at the
// end. Keeping them in registers saves the scan over a stored distance
// row, a quarter of the time.
struct NearestLanes {
  __m256i query_norm, best, second, best_row, row;
};

__attribute__((target("avx2"), always_inline)) inline NearestLanes StartLanes(const std::int32_t* query_norms) {
  NearestLanes l;
  l.query_norm = _mm256_setr_epi32(query_norms[0], query_norms[0], query_norms[1], query_norms[1], query_norms[2],
                                   query_norms[2], query_norms[3], query_norms[3]);
  l.best = _mm256_set1_epi32(NearestTwo::kNone);
  l.second = l.best;
  l.best_row = _mm256_set1_epi32(-1);
  l.row = _mm256_setr_epi32(0, 1, 0, 1, 0, 1, 0, 1);
  return l;
}

// Offers the next two train rows (their dot products, lane 2r + c, and
// their norms at norms_of_pair) to every lane.
__attribute__((target("avx2"), always_inline)) inline void OfferPair(NearestLanes& l, __m256i dots,
                                                                      const std::int32_t* norms_of_pair) {
  std::int64_t norm_pair;
  std::memcpy(&norm_pair, norms_of_pair, sizeof(norm_pair));
  const __m256i squared =
      _mm256_sub_epi32(_mm256_add_epi32(l.query_norm, _mm256_set1_epi64x(norm_pair)), _mm256_slli_epi32(dots, 1));
  const __m256i closer = _mm256_cmpgt_epi32(l.best, squared);
  l.second = _mm256_min_epi32(l.second, _mm256_max_epi32(l.best, squared));
  l.best = _mm256_min_epi32(l.best, squared);
  l.best_row = _mm256_blendv_epi8(l.best_row, l.row, closer);
  l.row = _mm256_add_epi32(l.row, _mm256_set1_epi32(2));
}

// Inlined into each kernel, so that the kernel's own exit clears the upper
// halves (vzeroupper): a call out of the AVX-512 loop left them dirty, and
// the SSE code that followed (RANSAC) ran at half speed.
__attribute__((target("avx2"), always_inline)) inline void StoreNearest(const NearestLanes& l, NearestTwo* out) {
  alignas(32) std::int32_t b[8], s[8], i[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(b), l.best);
  _mm256_store_si256(reinterpret_cast<__m256i*>(s), l.second);
  _mm256_store_si256(reinterpret_cast<__m256i*>(i), l.best_row);
  for (int r = 0; r < kTile; ++r) {
    const int even = 2 * r, odd = 2 * r + 1;
    const bool even_wins = b[even] < b[odd] || (b[even] == b[odd] && i[even] < i[odd]);
    NearestTwo& n = out[r];
    n.nearest = even_wins ? i[even] : i[odd];
    n.nearest_squared = std::min(b[even], b[odd]);
    n.second_squared = std::min({std::max(b[even], b[odd]), s[even], s[odd]});
  }
}

__attribute__((target("avx2"))) void NearestTwoAvx2(const std::int16_t* const* query, const std::int32_t* query_norms,
                                                     const std::int16_t* train, const std::int32_t* train_norms,
                                                     int pairs, NearestTwo* out) {
  NearestLanes lanes = StartLanes(query_norms);
  for (int p = 0; p < pairs; ++p) {
    const std::int16_t* t0 = train + static_cast<std::ptrdiff_t>(2 * p) * kDescriptorLength;
    OfferPair(lanes, Dots4x2Avx2(query, t0, t0 + kDescriptorLength), train_norms + 2 * p);
  }
  StoreNearest(lanes, out);
}

// The AVX-512 VNNI kernels: the AVX2 kernels' 4 x 2 tile, 64 values a step,
// each product and its sum one instruction (vpdpbusd: four unsigned query
// bytes times four signed train bytes added into 32 bits). Train bytes are
// shifted to signed by t - 128 (an exclusive or with 0x80), so the sums
// are q.t - 128 sum(q), which the shifted query norms take back: the same
// exact integers as the other kernels.

// The 16 lanes folded to 8. (GCC 12's _mm512_castsi512_si256 and unmasked
// extract read an undefined register and warn; the masked extract does not.)
__attribute__((target(PLACEREC_AVX512), always_inline)) inline __m256i Fold512(__m512i v) {
  return _mm256_add_epi32(_mm512_maskz_extracti64x4_epi64(0xFF, v, 0), _mm512_maskz_extracti64x4_epi64(0xFF, v, 1));
}

__attribute__((target(PLACEREC_AVX512), always_inline)) inline __m256i Dots4x2Avx512(const std::uint8_t* const* query,
                                                                                    const std::uint8_t* t0,
                                                                                    const std::uint8_t* t1) {
  constexpr int kStep = 64;
  const std::uint8_t* q0 = query[0];
  const std::uint8_t* q1 = query[1];
  const std::uint8_t* q2 = query[2];
  const std::uint8_t* q3 = query[3];
  const __m512i to_signed = _mm512_set1_epi8(static_cast<char>(0x80));
  __m512i a00 = _mm512_setzero_si512(), a01 = a00, a10 = a00, a11 = a00;
  __m512i a20 = a00, a21 = a00, a30 = a00, a31 = a00;
#pragma GCC unroll 2
  for (int k = 0; k < kDescriptorLength; k += kStep) {
    const __m512i b0 = _mm512_xor_si512(_mm512_loadu_si512(t0 + k), to_signed);
    const __m512i b1 = _mm512_xor_si512(_mm512_loadu_si512(t1 + k), to_signed);
    __m512i a = _mm512_loadu_si512(q0 + k);
    a00 = _mm512_dpbusd_epi32(a00, a, b0);
    a01 = _mm512_dpbusd_epi32(a01, a, b1);
    a = _mm512_loadu_si512(q1 + k);
    a10 = _mm512_dpbusd_epi32(a10, a, b0);
    a11 = _mm512_dpbusd_epi32(a11, a, b1);
    a = _mm512_loadu_si512(q2 + k);
    a20 = _mm512_dpbusd_epi32(a20, a, b0);
    a21 = _mm512_dpbusd_epi32(a21, a, b1);
    a = _mm512_loadu_si512(q3 + k);
    a30 = _mm512_dpbusd_epi32(a30, a, b0);
    a31 = _mm512_dpbusd_epi32(a31, a, b1);
  }
  const __m256i acc[8] = {Fold512(a00), Fold512(a01), Fold512(a10), Fold512(a11),
                          Fold512(a20), Fold512(a21), Fold512(a30), Fold512(a31)};
  return HorizontalSums8(acc);
}

__attribute__((target(PLACEREC_AVX512))) void SquaredDistancesAvx512(const std::uint8_t* query,
                                                                      const std::int32_t* query_norms,
                                                                      const std::uint8_t* train,
                                                                      const std::int32_t* train_norms,
                                                                      int train_rows, std::int32_t* out) {
  const std::uint8_t* const rows[kTile] = {query, query + kDescriptorLength, query + 2 * kDescriptorLength,
                                           query + 3 * kDescriptorLength};
  for (int j = 0; j < train_rows; j += 2) {
    const std::uint8_t* t0 = train + static_cast<std::ptrdiff_t>(j) * kDescriptorLength;
    StoreSquared(Dots4x2Avx512(rows, t0, t0 + kDescriptorLength), query_norms, train_norms, j, train_rows, out);
  }
}

__attribute__((target(PLACEREC_AVX512))) void NearestTwoAvx512(const std::uint8_t* const* query,
                                                                const std::int32_t* query_norms,
                                                                const std::uint8_t* train,
                                                                const std::int32_t* train_norms, int pairs,
                                                                NearestTwo* out) {
  NearestLanes lanes = StartLanes(query_norms);
  for (int p = 0; p < pairs; ++p) {
    const std::uint8_t* t0 = train + static_cast<std::ptrdiff_t>(2 * p) * kDescriptorLength;
    OfferPair(lanes, Dots4x2Avx512(query, t0, t0 + kDescriptorLength), train_norms + 2 * p);
  }
  StoreNearest(lanes, out);
}

// The smallest of the 16 lanes.
__attribute__((target(PLACEREC_AVX512), always_inline)) inline std::int32_t MinimumOf(__m512i v) {
  const __m256i eight =
      _mm256_min_epi32(_mm512_maskz_extracti64x4_epi64(0xFF, v, 0), _mm512_maskz_extracti64x4_epi64(0xFF, v, 1));
  __m128i four = _mm_min_epi32(_mm256_castsi256_si128(eight), _mm256_extracti128_si256(eight, 1));
  four = _mm_min_epi32(four, _mm_shuffle_epi32(four, 0x4E));
  four = _mm_min_epi32(four, _mm_shuffle_epi32(four, 0xB1));
  return _mm_cvtsi128_si32(four);
}

// SmallestIndices by rounds: each takes the smallest value left (the
// lowest lane among equals) and marks it taken. A tenth of the cells is a
// few rounds over a few vectors, without the insertion's mispredicted
// branches. Values are copied into `left`, padded to whole vectors.
__attribute__((target(PLACEREC_AVX512))) void SmallestIndicesAvx512(std::span<const std::int32_t> values,
                                                                     std::span<int> out,
                                                                     std::vector<std::int32_t>& left) {
  constexpr int kLanes = 16;
  const int vectors = (static_cast<int>(values.size()) + kLanes - 1) / kLanes;
  left.assign(static_cast<std::size_t>(vectors) * kLanes, NearestTwo::kNone);
  std::copy(values.begin(), values.end(), left.begin());
  for (int& index : out) {
    __m512i smallest = _mm512_set1_epi32(NearestTwo::kNone);
    for (int v = 0; v < vectors; ++v) {
      smallest = _mm512_mask_min_epi32(smallest, 0xFFFF, smallest, _mm512_loadu_si512(left.data() + v * kLanes));
    }
    const __m512i value = _mm512_set1_epi32(MinimumOf(smallest));
    int v = 0;
    __mmask16 equal = 0;
    for (; v < vectors; ++v) {
      equal = _mm512_cmpeq_epi32_mask(_mm512_loadu_si512(left.data() + v * kLanes), value);
      if (equal != 0) break;
    }
    index = v * kLanes + __builtin_ctz(equal);
    left[static_cast<std::size_t>(index)] = NearestTwo::kNone;
  }
}
#endif

// SmallestIndices on any CPU: an insertion into the short sorted list of
// the smallest so far.
void SmallestIndicesPortable(std::span<const std::int32_t> values, std::span<int> out) {
  const int wanted = static_cast<int>(out.size());
  int held = 0;
  for (int c = 0; c < static_cast<int>(values.size()); ++c) {
    const std::int32_t d = values[static_cast<std::size_t>(c)];
    if (held == wanted && d >= values[static_cast<std::size_t>(out[static_cast<std::size_t>(held - 1)])]) continue;
    int at = held < wanted ? held++ : held - 1;
    for (; at > 0 && values[static_cast<std::size_t>(out[static_cast<std::size_t>(at - 1)])] > d; --at) {
      out[static_cast<std::size_t>(at)] = out[static_cast<std::size_t>(at - 1)];
    }
    out[static_cast<std::size_t>(at)] = c;
  }
}

}  // namespace placerec::distance_kernels
