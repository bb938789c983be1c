// LandmarkIndex: the bucket search with one row a band shortlists exactly
// the landmarks the scan of the SIFT-count window does (same matches, same
// explanations), on random objects that overlap by varying shares, and
// still does after removals and new representatives.
#include "core/places/landmark_index.h"

#include <map>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

namespace placerec {
namespace {

cv::Mat RandomRows(std::mt19937& rng, int rows) {
  cv::Mat m(rows, 128, CV_8U);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 128; ++c) m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(rng() % 256);
  }
  return m;
}

// A share of `base`'s rows (each kept with probability `keep`), every value
// moved by up to +-6: another view of the same object.
StoredObject ViewOf(const cv::Mat& base, double keep, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat rows;
  for (int r = 0; r < base.rows; ++r) {
    if (u(rng) >= keep) continue;
    cv::Mat row = base.row(r).clone();
    for (int c = 0; c < 128; ++c) {
      const int v = row.at<std::uint8_t>(0, c) + static_cast<int>(rng() % 13) - 6;
      row.at<std::uint8_t>(0, c) = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
    }
    rows.push_back(row);
  }
  StoredObject object;
  object.descriptors = rows.empty() ? RandomRows(rng, 1) : rows;
  return object;
}

struct Fixture {
  std::vector<cv::Mat> bases;
  std::vector<StoredObject> landmarks;
  std::vector<StoredObject> queries;
};

// 30 base objects of 20-90 rows; 12 views of each filed (keeping 15-100% of
// the rows, so that more landmarks pass the filter than are verified and
// their ranking matters); one query view of each base and 10 unrelated ones.
Fixture MakeFixture() {
  std::mt19937 rng(2024);
  Fixture f;
  for (int b = 0; b < 30; ++b) f.bases.push_back(RandomRows(rng, 20 + static_cast<int>(rng() % 71)));
  for (const cv::Mat& base : f.bases) {
    for (int v = 0; v < 12; ++v) f.landmarks.push_back(ViewOf(base, 0.15 + 0.85 * v / 11.0, rng));
    f.queries.push_back(ViewOf(base, 0.7, rng));
  }
  for (int q = 0; q < 10; ++q) f.queries.push_back(ViewOf(RandomRows(rng, 50), 1.0, rng));
  return f;
}

void Fill(const Fixture& f, LandmarkIndex& index) {
  for (std::size_t i = 0; i < f.landmarks.size(); ++i) {
    index.Insert(ObjectKey{SceneId{static_cast<std::int64_t>(i + 1)}, 0}, f.landmarks[i]);
  }
}

// The same landmarks with the same correspondences, in the same order.
void ExpectSameMatches(const std::vector<LandmarkMatch>& expected, const std::vector<LandmarkMatch>& got,
                       std::size_t query) {
  ASSERT_EQ(got.size(), expected.size()) << "query " << query;
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].id, expected[k].id) << "query " << query << " match " << k;
    EXPECT_EQ(got[k].correspondences, expected[k].correspondences) << "query " << query << " match " << k;
  }
}

LandmarkIndexOptions Scan() {
  LandmarkIndexOptions options;
  options.search = SketchSearch::kScan;
  return options;
}

// One row a band from the ranking sketch: a shared band is an equal entry, the scan's own filter.
LandmarkIndexOptions OneRowBuckets() {
  LandmarkIndexOptions options = Scan();
  options.search = SketchSearch::kBuckets;
  options.band_rows = 1;
  options.band_sketches = 1;
  return options;
}

TEST(LandmarkIndex, BucketsWithOneRowABandShortlistWhatTheScanDoes) {
  const Fixture f = MakeFixture();
  ASSERT_TRUE(OneRowBuckets().Validate().ok());
  LandmarkIndex scan(Scan());
  LandmarkIndex buckets(OneRowBuckets());
  Fill(f, scan);
  Fill(f, buckets);
  const ObjectMatchOptions matching;
  int matched_queries = 0;
  for (std::size_t q = 0; q < f.queries.size(); ++q) {
    const std::vector<LandmarkMatch> expected = scan.FindAll(f.queries[q], matching);
    ExpectSameMatches(expected, buckets.FindAll(f.queries[q], matching), q);
    matched_queries += !expected.empty();
    for (std::size_t i = 0; i < f.landmarks.size(); ++i) {
      const LandmarkId id{SceneId{static_cast<std::int64_t>(i + 1)}, 0};
      EXPECT_EQ(buckets.Explain(f.queries[q], id), scan.Explain(f.queries[q], id)) << "query " << q << ", " << i;
    }
  }
  EXPECT_GE(matched_queries, 25) << "the views of a base object should match it";
  // More landmarks pass the filter than are verified, so the ranking was exercised.
  EXPECT_EQ(scan.probe_counts().verified, buckets.probe_counts().verified);
  EXPECT_GT(scan.probe_counts().verified, 5L * matched_queries);
  // The buckets judged fewer sketches than the window holds.
  EXPECT_LT(buckets.probe_counts().sketches_compared, scan.probe_counts().sketches_compared);
  EXPECT_EQ(buckets.probe_counts().window_objects, scan.probe_counts().window_objects);
}

// Retention's removals (PlaceDatabase::Remove): every third landmark loses
// its only member, every third after it is represented by a new member once
// its founder goes; the buckets forget and refile as the tree does.
TEST(LandmarkIndex, AfterRemovalsAndNewRepresentativesTheBucketsStillShortlistWhatTheScanDoes) {
  const Fixture f = MakeFixture();
  ASSERT_TRUE(OneRowBuckets().Validate().ok());
  LandmarkIndex scan(Scan());
  LandmarkIndex buckets(OneRowBuckets());
  std::map<ObjectKey, const StoredObject*> objects;
  for (std::size_t i = 0; i < f.landmarks.size(); ++i) {
    objects[ObjectKey{SceneId{static_cast<std::int64_t>(i + 1)}, 0}] = &f.landmarks[i];
  }
  for (std::size_t q = 0; q < f.queries.size(); ++q) {
    objects[ObjectKey{SceneId{static_cast<std::int64_t>(10000 + q)}, 0}] = &f.queries[q];
  }
  const LandmarkIndex::ObjectLookup object_of = [&](const ObjectKey& key) { return objects.at(key); };
  std::set<LandmarkId> gone;
  for (LandmarkIndex* index : {&scan, &buckets}) {
    Fill(f, *index);
    for (std::size_t i = 0; i < f.landmarks.size(); ++i) {
      const LandmarkId id{SceneId{static_cast<std::int64_t>(i + 1)}, 0};
      if (i % 3 == 0) {
        index->RemoveMember(id, id, object_of);
        gone.insert(id);
      } else if (i % 3 == 1 && i < f.queries.size()) {
        const ObjectKey member{SceneId{static_cast<std::int64_t>(10000 + i)}, 0};
        index->AddMember(id, member, *objects.at(member));
        index->RemoveMember(id, id, object_of);
        EXPECT_EQ(index->Representative(id)->descriptors.data, f.queries[i].descriptors.data);
      }
    }
  }
  EXPECT_EQ(scan.size(), f.landmarks.size() - gone.size());
  EXPECT_EQ(buckets.size(), scan.size());
  const ObjectMatchOptions matching;
  for (std::size_t q = 0; q < f.queries.size(); ++q) {
    const std::vector<LandmarkMatch> got = buckets.FindAll(f.queries[q], matching);
    ExpectSameMatches(scan.FindAll(f.queries[q], matching), got, q);
    for (const LandmarkMatch& match : got) EXPECT_EQ(gone.count(match.id), 0u) << "a removed landmark was found";
  }
}

TEST(LandmarkIndex, BucketsWithTwoRowsABandStillFindStrongViews) {
  const Fixture f = MakeFixture();
  LandmarkIndexOptions options;
  options.search = SketchSearch::kBuckets;
  options.band_rows = 2;
  LandmarkIndex index(options);
  Fill(f, index);
  const ObjectMatchOptions matching;
  for (std::size_t b = 0; b < f.bases.size(); ++b) {
    const std::vector<LandmarkMatch> matches = index.FindAll(f.queries[b], matching);
    ASSERT_FALSE(matches.empty()) << "base " << b;
    // Landmark i is view i % 12 of base i / 12.
    EXPECT_EQ(static_cast<std::size_t>(matches.front().id.scene.value - 1) / 12, b);
  }
}

// The search of many objects at once (PlaceDatabase's step 4) finds what
// each search alone does, and hands every shortlisted landmark's
// descriptors to the read-ahead once, before verifying any.
TEST(LandmarkIndex, SearchingManyAtOnceFindsWhatEachSearchDoesAndReadsTheShortlistsAhead) {
  const Fixture f = MakeFixture();
  LandmarkIndex alone(LandmarkIndexOptions{});
  LandmarkIndex together(LandmarkIndexOptions{});
  Fill(f, alone);
  Fill(f, together);
  std::set<const unsigned char*> landmark_rows;
  for (const StoredObject& o : f.landmarks) landmark_rows.insert(o.descriptors.data);
  std::vector<const StoredObject*> queries;
  for (const StoredObject& q : f.queries) queries.push_back(&q);
  const StoredObject no_sift;  // no descriptors: searched, nothing shortlisted
  queries.push_back(&no_sift);
  const ObjectMatchOptions matching;
  int calls = 0;
  std::size_t read_ahead = 0;
  const std::vector<std::vector<LandmarkMatch>> found =
      together.FindAll(queries, matching, [&](const std::vector<const cv::Mat*>& descriptors) {
        ++calls;
        read_ahead = descriptors.size();
        for (const cv::Mat* m : descriptors) EXPECT_EQ(landmark_rows.count(m->data), 1u) << "not a landmark's rows";
      });
  ASSERT_EQ(found.size(), queries.size());
  for (std::size_t q = 0; q < queries.size(); ++q) ExpectSameMatches(alone.FindAll(*queries[q], matching), found[q], q);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(static_cast<long>(read_ahead), together.probe_counts().verified);
  EXPECT_GT(read_ahead, f.bases.size());
  EXPECT_EQ(together.probe_counts().queries, alone.probe_counts().queries);
  EXPECT_EQ(together.probe_counts().verified, alone.probe_counts().verified);
}

TEST(LandmarkIndexOptions, BandRowsMustDivideTheBandEntries) {
  LandmarkIndexOptions options;
  for (const int rows : {1, 2, 4}) {
    options.band_rows = rows;
    EXPECT_TRUE(options.Validate().ok()) << rows;
  }
  for (const int rows : {0, 3, 5}) {
    options.band_rows = rows;
    EXPECT_FALSE(options.Validate().ok()) << rows;
  }
  options.band_rows = 3;
  options.band_sketches = 3;  // 96 entries, 32 bands of 3
  EXPECT_TRUE(options.Validate().ok());
  options.band_sketches = 0;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace placerec
