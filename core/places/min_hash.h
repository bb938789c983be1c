// The MinHash sketch behind the landmark index's signatures (see
// landmark_index.h): for each of kMinHashSize hash functions, the top 16
// bits of the smallest hash over a set of 32-bit codes. Hash function k is
// SplitMix64's finaliser of (code xor seeds[k]).
//
//   MinHashSketch sketch = MinHash(codes, seeds);
//
// Computing it is most of the cost of filing a landmark (32 hashes per code,
// a few hundred codes an object), and a rebuild files tens of thousands. So
// the 32 hashes of a code run in 64-bit vector lanes with AVX-512 when the
// CPU has it (checked once at run time); the portable loop gives the same
// values. Pure functions: thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace placerec {

inline constexpr int kMinHashSize = 32;
using MinHashSketch = std::array<std::uint16_t, kMinHashSize>;
using MinHashSeeds = std::array<std::uint64_t, kMinHashSize>;

// The sketch of a set of codes (duplicates do not change it); every entry is
// 0xffff for an empty set.
MinHashSketch MinHash(std::span<const std::uint32_t> codes, const MinHashSeeds& seeds);

// The same with the portable loop only, for tests and benchmarks.
MinHashSketch MinHashPortable(std::span<const std::uint32_t> codes, const MinHashSeeds& seeds);

}  // namespace placerec
