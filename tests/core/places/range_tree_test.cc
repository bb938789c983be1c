#include "core/places/range_tree.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <map>
#include <ostream>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace placerec {
namespace {

using KeyValue = std::pair<int, int>;
using Reference = std::multimap<int, int>;

// The AVL bound for N leaves, with the slack the brief allows: a leaf-oriented
// AVL tree of height h has at least Fib(h + 1) leaves, i.e. h <~ 1.44 log2 N.
double HeightBound(std::size_t leaves) { return 1.45 * std::log2(static_cast<double>(leaves) + 2) + 2; }

::testing::AssertionResult Healthy(const RangeTree<int>& tree) {
  const Status status = tree.CheckInvariants();
  if (!status.ok()) return ::testing::AssertionFailure() << status.ToString();
  if (tree.height() > HeightBound(tree.leaf_count())) {
    return ::testing::AssertionFailure() << "height " << tree.height() << " for "
                                         << tree.leaf_count() << " leaves";
  }
  return ::testing::AssertionSuccess();
}

// Everything the tree visits in [lo, hi], sorted; fails the test if leaves
// come out of key order, repeat a key, stray outside the range or are empty.
std::vector<KeyValue> TreeRange(const RangeTree<int>& tree, int lo, int hi) {
  std::vector<KeyValue> found;
  bool first = true;
  int last_key = 0;
  tree.ForEachInRange(lo, hi, [&](int key, std::span<const int> values) {
    EXPECT_TRUE(first || key > last_key) << "key " << key << " after " << last_key;
    EXPECT_GE(key, lo);
    EXPECT_LE(key, hi);
    EXPECT_FALSE(values.empty()) << "key " << key;
    first = false;
    last_key = key;
    for (int value : values) found.emplace_back(key, value);
  });
  std::sort(found.begin(), found.end());
  return found;
}

// The brute-force answer: a scan over every stored pair.
std::vector<KeyValue> ReferenceRange(const Reference& reference, int lo, int hi) {
  std::vector<KeyValue> found;
  for (const auto& [key, value] : reference) {
    if (lo <= key && key <= hi) found.emplace_back(key, value);
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::size_t DistinctKeys(const Reference& reference) {
  std::size_t distinct = 0;
  for (auto it = reference.begin(); it != reference.end(); it = reference.upper_bound(it->first)) {
    ++distinct;
  }
  return distinct;
}

bool EraseOne(Reference& reference, int key, int value) {
  auto [begin, end] = reference.equal_range(key);
  auto it = std::find_if(begin, end, [&](const auto& entry) { return entry.second == value; });
  if (it == end) return false;
  reference.erase(it);
  return true;
}

std::vector<int> Keys(const RangeTree<int>& tree, int lo, int hi) {
  std::vector<int> keys;
  tree.ForEachInRange(lo, hi, [&](int key, std::span<const int>) { keys.push_back(key); });
  return keys;
}

TEST(RangeTreeTest, EmptyTreeFindsNothingAndRemovesNothing) {
  RangeTree<int> tree;
  EXPECT_TRUE(tree.empty());
  EXPECT_EQ(tree.size(), 0u);
  EXPECT_EQ(tree.leaf_count(), 0u);
  EXPECT_EQ(tree.height(), 0);
  EXPECT_TRUE(Healthy(tree));
  EXPECT_TRUE(TreeRange(tree, INT_MIN, INT_MAX).empty());
  EXPECT_TRUE(TreeRange(tree, 0, 0).empty());
  EXPECT_FALSE(tree.Remove(0, 0));
  EXPECT_TRUE(Healthy(tree));
}

TEST(RangeTreeTest, OneKeyHoldsAllItsValuesInInsertionOrder) {
  RangeTree<int> tree;
  for (int value : {7, 3, 7, 9}) tree.Insert(30, value);
  EXPECT_EQ(tree.size(), 4u);
  EXPECT_EQ(tree.leaf_count(), 1u);
  EXPECT_EQ(tree.height(), 1);
  EXPECT_TRUE(Healthy(tree));
  std::vector<int> values;
  tree.ForEachInRange(30, 30, [&](int key, std::span<const int> span) {
    EXPECT_EQ(key, 30);
    values.assign(span.begin(), span.end());
  });
  EXPECT_EQ(values, (std::vector<int>{7, 3, 7, 9}));
}

TEST(RangeTreeTest, RemoveTakesOneEqualValueAndReportsAbsentOnes) {
  RangeTree<int> tree;
  for (int key : {10, 20, 30}) tree.Insert(key, 1);
  tree.Insert(20, 2);
  tree.Insert(20, 1);

  EXPECT_FALSE(tree.Remove(25, 1)) << "absent key between keys";
  EXPECT_FALSE(tree.Remove(40, 1)) << "absent key past every key";
  EXPECT_FALSE(tree.Remove(5, 1)) << "absent key before every key";
  EXPECT_FALSE(tree.Remove(20, 3)) << "present key, absent value";
  EXPECT_EQ(tree.size(), 5u);

  EXPECT_TRUE(tree.Remove(20, 1));  // one of the two equal values
  EXPECT_EQ(TreeRange(tree, 20, 20), (std::vector<KeyValue>{{20, 1}, {20, 2}}));
  EXPECT_TRUE(tree.Remove(20, 1));
  EXPECT_FALSE(tree.Remove(20, 1));
  EXPECT_EQ(tree.leaf_count(), 3u);
  EXPECT_TRUE(tree.Remove(20, 2));  // the leaf empties and goes
  EXPECT_EQ(tree.leaf_count(), 2u);
  EXPECT_EQ(Keys(tree, INT_MIN, INT_MAX), (std::vector<int>{10, 30}));
  EXPECT_TRUE(Healthy(tree));
}

TEST(RangeTreeTest, RangeEdgeCases) {
  RangeTree<int> tree;
  for (int key : {10, 20, 30, 40, 50}) tree.Insert(key, key);
  EXPECT_TRUE(Keys(tree, 40, 20).empty()) << "lo > hi";
  EXPECT_TRUE(Keys(tree, INT_MAX, INT_MIN).empty()) << "lo > hi, extreme";
  EXPECT_TRUE(Keys(tree, 21, 29).empty()) << "range between two keys";
  EXPECT_TRUE(Keys(tree, 51, 1000).empty()) << "range past every key";
  EXPECT_TRUE(Keys(tree, -1000, 9).empty()) << "range before every key";
  EXPECT_EQ(Keys(tree, 30, 30), (std::vector<int>{30})) << "single present key";
  EXPECT_TRUE(Keys(tree, 31, 31).empty()) << "single absent key";
  EXPECT_EQ(Keys(tree, 10, 10), (std::vector<int>{10})) << "first key alone";
  EXPECT_EQ(Keys(tree, 50, 50), (std::vector<int>{50})) << "last key alone";
  EXPECT_EQ(Keys(tree, 15, 45), (std::vector<int>{20, 30, 40})) << "bounds between keys";
  EXPECT_EQ(Keys(tree, 20, 40), (std::vector<int>{20, 30, 40})) << "bounds on keys";
  EXPECT_EQ(Keys(tree, 45, INT_MAX), (std::vector<int>{50})) << "open-ended above";
  EXPECT_EQ(Keys(tree, INT_MIN, INT_MAX), (std::vector<int>{10, 20, 30, 40, 50})) << "everything";
}

TEST(RangeTreeTest, ExtremeKeysAreOrdinaryKeys) {
  RangeTree<int> tree;
  for (int key : {INT_MAX, INT_MIN, 0, INT_MAX - 1, INT_MIN + 1}) tree.Insert(key, 0);
  EXPECT_TRUE(Healthy(tree));
  EXPECT_EQ(Keys(tree, INT_MIN, INT_MAX),
            (std::vector<int>{INT_MIN, INT_MIN + 1, 0, INT_MAX - 1, INT_MAX}));
  EXPECT_EQ(Keys(tree, INT_MAX, INT_MAX), (std::vector<int>{INT_MAX}));
  EXPECT_EQ(Keys(tree, INT_MIN, INT_MIN), (std::vector<int>{INT_MIN}));
}

// Fig. 2: "the query object contains 30 SIFT features, those objects that
// contain between 20~40 SIFT features in the database can be quickly found".
struct IndexObject {
  int scene = 0;
  int object = 0;
  bool operator==(const IndexObject&) const = default;
};

TEST(RangeTreeTest, PaperFig2QueryWith30FeaturesFinds20To40) {
  RangeTree<IndexObject> database;
  const std::vector<int> sift_counts = {5, 12, 19, 20, 25, 30, 30, 33, 40, 41, 57, 80, 140, 300};
  for (int i = 0; i < static_cast<int>(sift_counts.size()); ++i) {
    database.Insert(sift_counts[i], IndexObject{i / 4, i});
  }
  ASSERT_TRUE(database.CheckInvariants().ok()) << database.CheckInvariants().ToString();

  const int query_features = 30;
  // SIFT detection is 70%~90% stable [2]: a third either way.
  const int lo = query_features - query_features / 3;
  const int hi = query_features + query_features / 3;
  ASSERT_EQ(lo, 20);
  ASSERT_EQ(hi, 40);

  std::vector<int> counts;
  std::vector<int> objects;
  database.ForEachInRange(lo, hi, [&](int count, std::span<const IndexObject> found) {
    for (const IndexObject& candidate : found) {
      counts.push_back(count);
      objects.push_back(candidate.object);
    }
  });
  EXPECT_EQ(counts, (std::vector<int>{20, 25, 30, 30, 33, 40}));
  EXPECT_EQ(objects, (std::vector<int>{3, 4, 5, 6, 7, 8}));

  EXPECT_TRUE(database.Remove(30, IndexObject{1, 5}));
  EXPECT_FALSE(database.Remove(30, IndexObject{0, 5})) << "same object id, other scene";
  EXPECT_TRUE(database.CheckInvariants().ok());
}

// Sorted input is the worst case for an unbalanced tree; the AVL rotations
// must keep the height logarithmic.
TEST(RangeTreeTest, AscendingInsertionStaysBalanced) {
  RangeTree<int> tree;
  for (int key = 0; key < 4096; ++key) {
    tree.Insert(key, -key);
    if (key % 97 == 0) {
      ASSERT_TRUE(Healthy(tree)) << "after key " << key;
    }
  }
  ASSERT_TRUE(Healthy(tree));
  EXPECT_EQ(tree.leaf_count(), 4096u);
  EXPECT_LE(tree.height(), 16);  // 4096 leaves: 13 when perfect, AVL allows a little more
  EXPECT_EQ(TreeRange(tree, 1000, 1002), (std::vector<KeyValue>{{1000, -1000}, {1001, -1001}, {1002, -1002}}));
}

TEST(RangeTreeTest, DescendingInsertionStaysBalanced) {
  RangeTree<int> tree;
  for (int key = 4095; key >= 0; --key) {
    tree.Insert(key, key);
    if (key % 97 == 0) {
      ASSERT_TRUE(Healthy(tree)) << "after key " << key;
    }
  }
  ASSERT_TRUE(Healthy(tree));
  EXPECT_EQ(tree.leaf_count(), 4096u);
  EXPECT_LE(tree.height(), 16);
  EXPECT_EQ(Keys(tree, -5, 2), (std::vector<int>{0, 1, 2}));
}

// Draining from one end is the removal worst case: every rebalance is on the
// same spine.
TEST(RangeTreeTest, RemovingEverythingReturnsToEmpty) {
  for (bool from_front : {true, false}) {
    SCOPED_TRACE(from_front ? "removing ascending" : "removing descending");
    RangeTree<int> tree;
    for (int key = 0; key < 1000; ++key) {
      tree.Insert(key, 1);
      tree.Insert(key, 2);
    }
    for (int i = 0; i < 1000; ++i) {
      const int key = from_front ? i : 999 - i;
      ASSERT_TRUE(tree.Remove(key, 2));
      ASSERT_TRUE(tree.Remove(key, 1));
      ASSERT_FALSE(tree.Remove(key, 1));
      if (i % 37 == 0) {
        ASSERT_TRUE(Healthy(tree)) << "after removing key " << key;
      }
    }
    EXPECT_TRUE(tree.empty());
    EXPECT_EQ(tree.size(), 0u);
    EXPECT_EQ(tree.leaf_count(), 0u);
    EXPECT_EQ(tree.height(), 0);
    EXPECT_TRUE(Healthy(tree));
    EXPECT_TRUE(Keys(tree, INT_MIN, INT_MAX).empty());

    tree.Insert(5, 5);  // and it is usable again
    EXPECT_EQ(Keys(tree, 0, 10), (std::vector<int>{5}));
    EXPECT_TRUE(Healthy(tree));
  }
}

TEST(RangeTreeTest, ClearEmptiesAndTreeIsReusable) {
  RangeTree<int> tree;
  for (int key = 0; key < 100; ++key) tree.Insert(key % 10, key);
  tree.Clear();
  EXPECT_TRUE(tree.empty());
  EXPECT_TRUE(Healthy(tree));
  EXPECT_TRUE(Keys(tree, INT_MIN, INT_MAX).empty());
  tree.Insert(3, 3);
  EXPECT_EQ(tree.size(), 1u);
  EXPECT_TRUE(Healthy(tree));
}

TEST(RangeTreeTest, CopyIsDeepAndBalanced) {
  RangeTree<int> original;
  for (int key = 0; key < 500; ++key) original.Insert(key * 3 % 500, key);
  original.Insert(7, 1234);
  RangeTree<int> copy(original);
  ASSERT_TRUE(Healthy(copy));
  EXPECT_EQ(TreeRange(copy, INT_MIN, INT_MAX), TreeRange(original, INT_MIN, INT_MAX));
  EXPECT_EQ(copy.size(), original.size());
  EXPECT_LE(copy.height(), 10);  // 500 leaves, rebuilt perfectly: ceil(log2 500) + 1

  ASSERT_TRUE(copy.Remove(7, 1234));
  copy.Insert(1000, 0);
  EXPECT_EQ(original.size(), 501u);
  EXPECT_EQ(Keys(original, 1000, 1000).size(), 0u);
  EXPECT_EQ(TreeRange(original, 7, 7).size(), 2u);
  EXPECT_TRUE(Healthy(original));
  EXPECT_TRUE(Healthy(copy));

  RangeTree<int> assigned;
  assigned.Insert(1, 1);
  assigned = original;
  EXPECT_EQ(TreeRange(assigned, INT_MIN, INT_MAX), TreeRange(original, INT_MIN, INT_MAX));
  EXPECT_TRUE(Healthy(assigned));

  RangeTree<int> empty_copy{RangeTree<int>()};
  EXPECT_TRUE(empty_copy.empty());
  EXPECT_TRUE(Healthy(empty_copy));
}

TEST(RangeTreeTest, MoveTransfersAndEmptiesTheSource) {
  RangeTree<int> source;
  for (int key = 0; key < 50; ++key) source.Insert(key, key);
  const std::vector<KeyValue> before = TreeRange(source, INT_MIN, INT_MAX);

  RangeTree<int> moved(std::move(source));
  EXPECT_EQ(TreeRange(moved, INT_MIN, INT_MAX), before);
  EXPECT_TRUE(Healthy(moved));
  EXPECT_TRUE(source.empty());  // NOLINT(bugprone-use-after-move): moved-from is specified empty
  EXPECT_TRUE(Healthy(source));
  source.Insert(1, 1);  // and usable
  EXPECT_TRUE(Healthy(source));

  RangeTree<int> target;
  target.Insert(99, 99);
  target = std::move(moved);
  EXPECT_EQ(TreeRange(target, INT_MIN, INT_MAX), before);
  EXPECT_TRUE(Healthy(target));
  EXPECT_TRUE(moved.empty());  // NOLINT(bugprone-use-after-move)
}

// Random interleaved inserts, removals (present and absent) and range queries,
// checked against a brute-force scan of a std::multimap.
struct RandomCase {
  std::string name;
  unsigned seed;
  int min_key;
  int max_key;
  int max_value;      // values in [0, max_value]: small means repeated (key, value) pairs
  int operations;
  int insert_weight;  // relative odds of insert : remove present : remove random : query
  int remove_weight;
  int absent_weight;
  int query_weight;
};

void PrintTo(const RandomCase& c, std::ostream* os) { *os << c.name; }

class RangeTreeRandomTest : public ::testing::TestWithParam<RandomCase> {};

// A query window of one of the shapes worth covering.
std::pair<int, int> RandomWindow(std::mt19937& rng, const RandomCase& c) {
  const int span = c.max_key - c.min_key;
  std::uniform_int_distribution<int> key(c.min_key - span / 4 - 1, c.max_key + span / 4 + 1);
  switch (std::uniform_int_distribution<int>(0, 5)(rng)) {
    case 0: {  // single key
      const int k = key(rng);
      return {k, k};
    }
    case 1: {  // inverted: must find nothing
      const int a = key(rng);
      return {a + 1 + std::uniform_int_distribution<int>(0, span + 1)(rng), a};
    }
    case 2:  // beyond every key, above or below
      return std::uniform_int_distribution<int>(0, 1)(rng) == 0
                 ? std::pair{c.max_key + 1, c.max_key + 1 + span}
                 : std::pair{c.min_key - 1 - span, c.min_key - 1};
    case 3: {  // the paper's window: a third either side of a SIFT count
      const int q = std::uniform_int_distribution<int>(c.min_key, c.max_key)(rng);
      return {q - std::abs(q) / 3, q + std::abs(q) / 3};
    }
    default: {  // arbitrary
      int a = key(rng);
      int b = key(rng);
      return {std::min(a, b), std::max(a, b)};
    }
  }
}

TEST_P(RangeTreeRandomTest, MatchesMultimapScan) {
  const RandomCase& c = GetParam();
  std::mt19937 rng(c.seed);
  std::uniform_int_distribution<int> key_of(c.min_key, c.max_key);
  std::uniform_int_distribution<int> value_of(0, c.max_value);
  std::discrete_distribution<int> operation_of(
      {double(c.insert_weight), double(c.remove_weight), double(c.absent_weight), double(c.query_weight)});

  RangeTree<int> tree;
  Reference reference;
  int removals = 0;
  int failed_removals = 0;
  int nonempty_queries = 0;
  for (int op = 0; op < c.operations; ++op) {
    SCOPED_TRACE("operation " + std::to_string(op));
    switch (operation_of(rng)) {
      case 0: {
        const int k = key_of(rng);
        const int v = value_of(rng);
        tree.Insert(k, v);
        reference.emplace(k, v);
        break;
      }
      case 1: {  // a pair that is present, when there is one
        if (reference.empty()) break;
        auto it = std::next(reference.begin(),
                            std::uniform_int_distribution<long>(0, long(reference.size()) - 1)(rng));
        const auto [k, v] = *it;
        ASSERT_TRUE(tree.Remove(k, v)) << k << "," << v;
        reference.erase(it);
        ++removals;
        break;
      }
      case 2: {  // any pair, often absent: keys a little past the range too
        const int k = key_of(rng) + std::uniform_int_distribution<int>(-1, 1)(rng);
        const int v = value_of(rng) + std::uniform_int_distribution<int>(0, 1)(rng);
        const bool expected = EraseOne(reference, k, v);
        ASSERT_EQ(tree.Remove(k, v), expected) << k << "," << v;
        (expected ? removals : failed_removals)++;
        break;
      }
      default: {
        const auto [lo, hi] = RandomWindow(rng, c);
        const std::vector<KeyValue> expected = ReferenceRange(reference, lo, hi);
        ASSERT_EQ(TreeRange(tree, lo, hi), expected) << "[" << lo << ", " << hi << "]";
        nonempty_queries += expected.empty() ? 0 : 1;
        break;
      }
    }
    ASSERT_EQ(tree.size(), reference.size());
    ASSERT_EQ(tree.empty(), reference.empty());
    if (op % 5 == 0) {
      ASSERT_TRUE(Healthy(tree));
      ASSERT_EQ(tree.leaf_count(), DistinctKeys(reference));
    }
  }
  ASSERT_TRUE(Healthy(tree));
  EXPECT_EQ(TreeRange(tree, INT_MIN, INT_MAX), ReferenceRange(reference, INT_MIN, INT_MAX));
  // The mix really exercised every path.
  EXPECT_GT(removals, 0);
  EXPECT_GT(failed_removals, 0);
  EXPECT_GT(nonempty_queries, 0);

  // Drain in random order: every removal succeeds and the tree ends empty.
  std::vector<KeyValue> remaining(reference.begin(), reference.end());
  std::shuffle(remaining.begin(), remaining.end(), rng);
  for (std::size_t i = 0; i < remaining.size(); ++i) {
    ASSERT_TRUE(tree.Remove(remaining[i].first, remaining[i].second));
    if (i % 11 == 0) {
      ASSERT_TRUE(Healthy(tree)) << "drain step " << i;
    }
  }
  EXPECT_TRUE(tree.empty());
  EXPECT_TRUE(Healthy(tree));
}

INSTANTIATE_TEST_SUITE_P(
    Mixes, RangeTreeRandomTest,
    ::testing::Values(
        // Many duplicates of few keys: leaves hold long value lists.
        RandomCase{"FewKeysManyDuplicates", 1, 0, 7, 3, 6000, 5, 2, 2, 3},
        // Many distinct keys: deep tree, frequent rotations on insert and remove.
        RandomCase{"ManyDistinctKeys", 2, -1000000, 1000000, 1000000, 6000, 5, 2, 1, 3},
        // The paper's setting: SIFT counts of salient objects.
        RandomCase{"SiftCounts", 3, 5, 300, 50, 8000, 5, 3, 1, 3},
        // Removal-heavy around a small population: the tree repeatedly
        // shrinks to nothing and grows back.
        RandomCase{"ChurnNearEmpty", 4, 0, 40, 2, 6000, 3, 3, 2, 2},
        // Growth then a long mixed phase over a mid-size key set.
        RandomCase{"GrowThenMix", 5, -500, 500, 20, 10000, 8, 2, 1, 2}),
    [](const ::testing::TestParamInfo<RandomCase>& case_info) { return case_info.param.name; });

}  // namespace
}  // namespace placerec
