// MinHash: the dispatched version (AVX-512 where the CPU has it) gives the
// portable loop's sketch, and the sketch is a function of the set of codes.
#include "core/places/min_hash.h"

#include <algorithm>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace placerec {
namespace {

MinHashSeeds RandomSeeds(std::mt19937_64& rng) {
  MinHashSeeds seeds;
  for (std::uint64_t& s : seeds) s = rng();
  return seeds;
}

TEST(MinHash, DispatchedEqualsPortableOnRandomSets) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const MinHashSeeds seeds = RandomSeeds(rng);
    std::vector<std::uint32_t> codes(static_cast<std::size_t>(rng() % 600));
    for (std::uint32_t& c : codes) c = static_cast<std::uint32_t>(rng());
    EXPECT_EQ(MinHash(codes, seeds), MinHashPortable(codes, seeds)) << trial;
  }
}

TEST(MinHash, DependsOnTheSetOnly) {
  std::mt19937_64 rng(12);
  const MinHashSeeds seeds = RandomSeeds(rng);
  std::vector<std::uint32_t> codes = {5, 900, 77, 123456, 5, 900};
  const MinHashSketch sketch = MinHash(codes, seeds);
  std::sort(codes.begin(), codes.end());
  codes.erase(std::unique(codes.begin(), codes.end()), codes.end());
  EXPECT_EQ(MinHash(codes, seeds), sketch);
  codes.push_back(42);
  EXPECT_NE(MinHash(codes, seeds), sketch);  // 32 minima: a new code lowers some with near certainty
}

TEST(MinHash, EmptySetIsAllOnes) {
  std::mt19937_64 rng(13);
  const MinHashSketch sketch = MinHash({}, RandomSeeds(rng));
  for (const std::uint16_t v : sketch) EXPECT_EQ(v, 0xffff);
}

}  // namespace
}  // namespace placerec
