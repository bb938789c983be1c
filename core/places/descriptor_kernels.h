// The distance kernels of descriptor_distance.cc, one tile of query rows
// at a time; internal to core/places (descriptor_distance.h is the API).
// Each x86 kernel is declared with the target it is compiled for.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/places/descriptor_distance.h"

#if defined(__x86_64__) || defined(__i386__)
#define PLACEREC_X86 1
#endif
#define PLACEREC_AVX512 "avx2,avx512f,avx512bw,avx512vnni"

namespace placerec::distance_kernels {

inline constexpr int kTile = DescriptorRows::kRowPadding;  // query rows per kernel call

// Rows held for `rows` rows: up to a multiple of kRowPadding.
inline int PaddedRows(int rows) { return (rows + kTile - 1) / kTile * kTile; }

// Squared distances of kTile query rows (consecutive, padded) to every
// padded train row: out[r * train_rows + j]. Products summed in 32 bits
// are exact (at most 128 * 255^2). Value is the rows' form a kernel reads
// (16-bit values, or bytes for the VNNI kernel), query_norms the norms it
// adds (squared norms, or shifted norms for the VNNI kernel).
template <typename Value>
using SquaredDistancesFn = void (*)(const Value* query, const std::int32_t* query_norms, const Value* train,
                                    const std::int32_t* train_norms, int train_rows, std::int32_t* out);

// The two nearest of `pairs` * 2 train rows for kTile query rows (row
// pointers, so listed rows are read where they lie).
template <typename Value>
using NearestTwoFn = void (*)(const Value* const* query, const std::int32_t* query_norms, const Value* train,
                              const std::int32_t* train_norms, int pairs, NearestTwo* out);

// One row's squared distance to one other, exact, from their squared
// norms. GCC vectorises the dot product of 16-bit rows into 16-bit
// multiply-adds (pmaddwd) for any x86-64, and plainly elsewhere.
template <typename Value>
std::int32_t SquaredDistance(const Value* a, std::int32_t a_norm, const Value* b, std::int32_t b_norm) {
  std::int32_t dot = 0;
  for (int k = 0; k < kDescriptorLength; ++k) dot += a[k] * b[k];
  return a_norm + b_norm - 2 * dot;
}

void SquaredDistancesPortable(const std::int16_t* query, const std::int32_t* query_norms,
                              const std::int16_t* train, const std::int32_t* train_norms, int train_rows,
                              std::int32_t* out);
void SmallestIndicesPortable(std::span<const std::int32_t> values, std::span<int> out);

#if PLACEREC_X86
__attribute__((target("avx2"))) void SquaredDistancesAvx2(const std::int16_t* query,
                                                           const std::int32_t* query_norms,
                                                           const std::int16_t* train,
                                                           const std::int32_t* train_norms, int train_rows,
                                                           std::int32_t* out);
__attribute__((target("avx2"))) void NearestTwoAvx2(const std::int16_t* const* query, const std::int32_t* query_norms,
                                                     const std::int16_t* train, const std::int32_t* train_norms,
                                                     int pairs, NearestTwo* out);
__attribute__((target(PLACEREC_AVX512))) void SquaredDistancesAvx512(const std::uint8_t* query,
                                                                      const std::int32_t* query_norms,
                                                                      const std::uint8_t* train,
                                                                      const std::int32_t* train_norms,
                                                                      int train_rows, std::int32_t* out);
__attribute__((target(PLACEREC_AVX512))) void NearestTwoAvx512(const std::uint8_t* const* query,
                                                                const std::int32_t* query_norms,
                                                                const std::uint8_t* train,
                                                                const std::int32_t* train_norms, int pairs,
                                                                NearestTwo* out);
// Values are copied into `left`, padded to whole vectors.
__attribute__((target(PLACEREC_AVX512))) void SmallestIndicesAvx512(std::span<const std::int32_t> values,
                                                                     std::span<int> out,
                                                                     std::vector<std::int32_t>& left);
#endif

}  // namespace placerec::distance_kernels
