// The object matcher on real descriptors: salient objects of Strecha photos
// through the default pipeline. Scene against scene and object against
// object, the new matcher gives exactly what the old BFMatcher-based one
// gave (tests/core/places/object_matcher_reference.h), one-way and mutual, and
// every distance kernel finds the same neighbours as a brute-force scan.
#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/descriptor_distance.h"
#include "core/places/object_matcher.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "tests/core/places/object_matcher_reference.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

// Photos 0-3 of castle-P30 (neighbouring views) and 0 of Herz-Jesus-P25 (another place).
const std::vector<StoredScene>& Scenes() {
  static const std::vector<StoredScene> scenes = [] {
    std::vector<StoredScene> out;
    Pipeline pipeline(PipelineOptions{});
    const std::vector<std::string> castle = testing::StrechaImages("strecha-768/castle-P30");
    const std::vector<std::string> herz = testing::StrechaImages("strecha-768/Herz-Jesus-P25");
    std::vector<std::string> paths(castle.begin(), castle.begin() + std::min<std::size_t>(4, castle.size()));
    if (!herz.empty()) paths.push_back(herz[0]);
    for (const std::string& path : paths) {
      Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(path));
      if (scene.ok()) out.push_back(ToStoredScene(*scene, RobotId{"test"}, 0.0));
    }
    return out;
  }();
  return scenes;
}

#define REQUIRE_SCENES()                                    \
  PLACEREC_REQUIRE_DATA();                                  \
  ASSERT_GE(Scenes().size(), 5u) << "castle-P30 / Herz-Jesus-P25 photos missing"

TEST(ObjectMatcherDataTest, SceneMatchingEqualsTheBFMatcherOneWayAndMutual) {
  REQUIRE_SCENES();
  for (const bool mutual : {false, true}) {
    ObjectMatchOptions options;
    options.mutual = mutual;
    int matched = 0;
    for (const StoredScene& c : Scenes()) {
      const SceneMatcher matcher(c.objects, options);
      for (const StoredScene& m : Scenes()) {
        if (&c == &m) continue;
        const SceneMatch expected = reference::MatchSceneObjects(c.objects, m.objects, options);
        const SceneMatch actual = matcher.Match(m.objects);
        EXPECT_EQ(expected.pairs, actual.pairs) << "mutual " << mutual;
        EXPECT_EQ(expected.points_query, actual.points_query);
        EXPECT_EQ(expected.points_other, actual.points_other);
        if (!expected.pairs.empty()) ++matched;
      }
    }
    EXPECT_GT(matched, 0) << "no scene pair matched: the comparison tested nothing";
  }
}

TEST(ObjectMatcherDataTest, ObjectCorrespondencesEqualTheBFMatcher) {
  REQUIRE_SCENES();
  const ObjectMatchOptions options;
  const StoredScene& a = Scenes()[0];
  const StoredScene& b = Scenes()[1];
  int nonzero = 0;
  for (const StoredObject& oa : a.objects) {
    for (const StoredObject& ob : b.objects) {
      const int expected = reference::ObjectCorrespondences(oa, ob, options);
      EXPECT_EQ(expected, ObjectCorrespondences(oa, ob, options));
      if (expected > 0) ++nonzero;
    }
  }
  EXPECT_GT(nonzero, 0);
}

TEST(ObjectMatcherDataTest, EveryKernelFindsTheBruteForceNeighbours) {
  REQUIRE_SCENES();
  const StackedDescriptors query(Scenes()[0].objects);
  const StackedDescriptors train(Scenes()[1].objects);
  const int nq = query.rows.rows();
  const int nt = train.rows.rows();
  ASSERT_GT(nq, 100);
  ASSERT_GT(nt, 100);
  std::vector<NearestTwo> expected(static_cast<std::size_t>(nq));
  std::vector<int> expected_back(static_cast<std::size_t>(nt), -1);
  std::vector<std::int32_t> back_squared(static_cast<std::size_t>(nt), NearestTwo::kNone);
  for (int q = 0; q < nq; ++q) {
    NearestTwo& n = expected[static_cast<std::size_t>(q)];
    for (int t = 0; t < nt; ++t) {
      std::int32_t d = 0;
      for (int k = 0; k < kDescriptorLength; ++k) {
        const int diff = query.rows.value(q, k) - train.rows.value(t, k);
        d += diff * diff;
      }
      if (d < n.nearest_squared) {
        n.second_squared = n.nearest_squared;
        n.nearest_squared = d;
        n.nearest = t;
      } else if (d < n.second_squared) {
        n.second_squared = d;
      }
      if (d < back_squared[static_cast<std::size_t>(t)]) {
        back_squared[static_cast<std::size_t>(t)] = d;
        expected_back[static_cast<std::size_t>(t)] = q;
      }
    }
  }
  for (const DistanceKernel kernel : AllDistanceKernels()) {
    if (!KernelSupported(kernel)) continue;
    SCOPED_TRACE(KernelName(kernel));
    for (const bool with_back : {false, true}) {
      std::vector<NearestTwo> actual(static_cast<std::size_t>(nq));
      std::vector<int> back(with_back ? static_cast<std::size_t>(nt) : 0);
      FindNearestTwo(query.rows, train.rows, actual, back, kernel);
      for (int q = 0; q < nq; ++q) {
        const NearestTwo& e = expected[static_cast<std::size_t>(q)];
        const NearestTwo& a = actual[static_cast<std::size_t>(q)];
        ASSERT_EQ(e.nearest, a.nearest) << "row " << q << " back " << with_back;
        ASSERT_EQ(e.nearest_squared, a.nearest_squared) << "row " << q;
        ASSERT_EQ(e.second_squared, a.second_squared) << "row " << q;
      }
      if (with_back) {
        EXPECT_EQ(expected_back, back);
      }
    }
  }
}

}  // namespace
}  // namespace placerec
