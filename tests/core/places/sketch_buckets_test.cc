// SketchBuckets against a brute-force scan of every filed sketch: the same
// candidates (the landmarks in the count window sharing a band, with the
// number of bands shared) for one, two and four rows a band, before and
// after removals.
#include "core/places/sketch_buckets.h"

#include <algorithm>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/min_hash.h"

namespace placerec {
namespace {

struct Filed {
  MinHashSketch sketch;
  int sift_count = 0;
};

// Entries from a small alphabet, so that sketches share bands often.
MinHashSketch RandomSketch(std::mt19937& rng, int alphabet) {
  MinHashSketch s;
  for (std::uint16_t& e : s) e = static_cast<std::uint16_t>(rng() % static_cast<unsigned>(alphabet));
  return s;
}

std::vector<SketchBuckets::Candidate> BruteForce(const std::map<std::uint32_t, Filed>& filed,
                                                 const MinHashSketch& query, int lo, int hi, int rows) {
  std::vector<SketchBuckets::Candidate> out;
  for (const auto& [slot, f] : filed) {  // ascending slot
    if (f.sift_count < lo || f.sift_count > hi) continue;
    int shared = 0;
    for (int band = 0; band < kMinHashSize / rows; ++band) {
      bool equal = true;
      for (int r = 0; r < rows; ++r) equal &= f.sketch[band * rows + r] == query[band * rows + r];
      shared += equal;
    }
    if (shared > 0) out.push_back(SketchBuckets::Candidate{slot, shared});
  }
  return out;
}

class SketchBucketsTest : public testing::TestWithParam<int> {};

TEST_P(SketchBucketsTest, CandidatesEqualBruteForceBeforeAndAfterRemovals) {
  const int rows = GetParam();
  const int alphabet = rows == 1 ? 40 : rows == 2 ? 6 : 3;
  std::mt19937 rng(static_cast<unsigned>(100 + rows));
  SketchBuckets buckets(rows, kMinHashSize / rows);
  EXPECT_EQ(buckets.bands(), kMinHashSize / rows);
  std::map<std::uint32_t, Filed> filed;
  for (std::uint32_t slot = 0; slot < 500; ++slot) {
    const Filed f{RandomSketch(rng, alphabet), static_cast<int>(rng() % 100)};
    buckets.Insert(slot, f.sketch, f.sift_count);
    filed[slot] = f;
  }
  const auto check = [&](const char* when) {
    long nonempty = 0;
    for (int q = 0; q < 50; ++q) {
      const MinHashSketch query = RandomSketch(rng, alphabet);
      const int lo = static_cast<int>(rng() % 60);
      const int hi = lo + static_cast<int>(rng() % 50);
      long read = 0;
      std::vector<SketchBuckets::Candidate> got = buckets.Candidates(query, lo, hi, &read);
      std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return a.slot < b.slot; });
      EXPECT_EQ(got, BruteForce(filed, query, lo, hi, rows)) << when << ", query " << q;
      EXPECT_GE(read, static_cast<long>(got.size()));
      nonempty += !got.empty();
    }
    EXPECT_GT(nonempty, 10) << when << ": the random sketches should share bands";
  };
  check("after inserts");
  EXPECT_EQ(buckets.size(), 500u);
  for (std::uint32_t slot = 0; slot < 500; slot += 3) {
    EXPECT_TRUE(buckets.Remove(slot, filed[slot].sketch, filed[slot].sift_count)) << slot;
    filed.erase(slot);
  }
  EXPECT_EQ(buckets.size(), filed.size());
  check("after removals");
}

INSTANTIATE_TEST_SUITE_P(RowsPerBand, SketchBucketsTest, testing::Values(1, 2, 4));

TEST(SketchBuckets, RemoveOfWhatWasNotFiledChangesNothing) {
  std::mt19937 rng(7);
  SketchBuckets buckets(2, 16);
  const MinHashSketch a = RandomSketch(rng, 1000);
  MinHashSketch b = a;
  b[31] = static_cast<std::uint16_t>(a[31] + 1);  // one band differs
  buckets.Insert(4, a, 30);
  const std::size_t filed_bytes = buckets.memory_bytes();
  EXPECT_FALSE(buckets.Remove(5, a, 30));   // another slot
  EXPECT_FALSE(buckets.Remove(4, b, 30));   // another sketch
  EXPECT_FALSE(buckets.Remove(4, a, 31));   // another count
  ASSERT_EQ(buckets.Candidates(a, 0, 100).size(), 1u);
  EXPECT_EQ(buckets.Candidates(a, 0, 100).front().shared_bands, 16);
  EXPECT_TRUE(buckets.Remove(4, a, 30));
  EXPECT_FALSE(buckets.Remove(4, a, 30));  // already gone
  EXPECT_TRUE(buckets.Candidates(a, 0, 100).empty());
  EXPECT_EQ(buckets.size(), 0u);
  EXPECT_LT(buckets.memory_bytes(), filed_bytes) << "emptied buckets are dropped";
}

TEST(SketchBuckets, KeepsToTheCountWindow) {
  SketchBuckets buckets(1, 32);
  MinHashSketch s{};
  buckets.Insert(0, s, 19);
  buckets.Insert(1, s, 20);
  buckets.Insert(2, s, 40);
  buckets.Insert(3, s, 41);
  std::vector<SketchBuckets::Candidate> got = buckets.Candidates(s, 20, 40);
  std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return a.slot < b.slot; });
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], (SketchBuckets::Candidate{1, 32}));
  EXPECT_EQ(got[1], (SketchBuckets::Candidate{2, 32}));
}

}  // namespace
}  // namespace placerec
