// Step 5 against the whole query frame (core/frame_matcher.h), on real
// photos: a stored scene's objects find more correspondences among every
// descriptor of the next view than among its salient objects alone, no
// stored descriptor is used twice, and an unrelated photo finds few.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/places/frame_matcher.h"
#include "core/segmentation/pipeline.h"
#include "core/places/place_database.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

SceneDescription Describe(Pipeline& pipeline, const std::string& path) {
  Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(path));
  EXPECT_TRUE(scene.ok()) << path;
  return scene.ok() ? std::move(*scene) : SceneDescription{};
}

// Castle-P30 0002 as the current frame, 0001 stored before it, and
// Herz-Jesus-P25 0000 stored as another place.
struct Views {
  SceneDescription query;
  StoredScene stored;
  StoredScene unrelated;
};

std::optional<Views> LoadViews() {
  const std::vector<std::string> castle = testing::StrechaImages("strecha-768/castle-P30");
  const std::vector<std::string> herz = testing::StrechaImages("strecha-768/Herz-Jesus-P25");
  if (castle.size() < 3 || herz.empty()) return std::nullopt;
  Pipeline pipeline(PipelineOptions{});
  return Views{Describe(pipeline, castle[2]), ToStoredScene(Describe(pipeline, castle[1]), RobotId{"r1"}, 0.0),
               ToStoredScene(Describe(pipeline, herz[0]), RobotId{"r1"}, 0.0)};
}

TEST(FrameMatcher, TheWholeFrameFindsMoreThanItsObjects) {
  PLACEREC_REQUIRE_DATA();
  const std::optional<Views> views = LoadViews();
  ASSERT_TRUE(views.has_value()) << "castle-P30 or Herz-Jesus-P25 photos missing";
  const SceneDescription& query = views->query;
  const StoredScene& stored = views->stored;
  const StoredScene& unrelated = views->unrelated;
  ASSERT_EQ(query.keypoints.size(), static_cast<std::size_t>(query.descriptors.rows));
  ASSERT_EQ(query.object_of_keypoint.size(), query.keypoints.size());

  const QueryFrame whole = QueryFrameOf(query);
  EXPECT_EQ(whole.points.size(), query.keypoints.size());
  const QueryFrame objects_only = QueryFrameOf(ToStoredScene(query, RobotId{"r1"}, 0.0).objects);
  EXPECT_EQ(objects_only.points.size(), static_cast<std::size_t>(query.sift_kept));

  const ObjectMatchOptions options = PlaceDatabaseOptions{}.frame_matching;
  const FrameMatch full = FrameMatcher(whole, options).Match(stored.objects);
  const FrameMatch salient = FrameMatcher(objects_only, options).Match(stored.objects);
  const FrameMatch chance = FrameMatcher(whole, options).Match(unrelated.objects);
  std::printf("castle 0002 vs stored 0001: %zu correspondences with the whole frame, %zu with its objects; "
              "Herz-Jesus 0000: %zu\n",
              full.points_query.size(), salient.points_query.size(), chance.points_query.size());
  EXPECT_GT(4 * full.points_query.size(), 5 * salient.points_query.size());
  EXPECT_GT(full.points_query.size(), 4 * chance.points_query.size());
  EXPECT_GT(full.other_objects_refound, chance.other_objects_refound);

  int stored_rows = 0;
  for (const StoredObject& o : stored.objects) stored_rows += o.descriptors.rows;
  EXPECT_LE(full.points_query.size(), static_cast<std::size_t>(stored_rows));
  ASSERT_EQ(full.query_object.size(), full.points_query.size());
  ASSERT_EQ(full.other_object.size(), full.points_query.size());
  std::vector<int> per_object(stored.objects.size(), 0);
  for (const int o : full.other_object) ++per_object[static_cast<std::size_t>(o)];
  for (std::size_t o = 0; o < stored.objects.size(); ++o) {
    EXPECT_LE(per_object[o], stored.objects[o].descriptors.rows) << "a stored descriptor used twice";
  }
  std::set<int> query_objects, other_objects;
  for (const ObjectPair& pair : full.pairs) {
    EXPECT_TRUE(query_objects.insert(pair.query).second) << "pairs not one to one";
    EXPECT_TRUE(other_objects.insert(pair.other).second) << "pairs not one to one";
    EXPECT_GE(pair.correspondences, options.min_correspondences);
  }
}

// The geometric check through the cells: the next view passes the inlier
// floor by far, a photo of another building does not reach it.
TEST(FrameMatcher, TheGeometricCheckPassesTheNextViewAndRefusesAnotherPlace) {
  PLACEREC_REQUIRE_DATA();
  const std::optional<Views> views = LoadViews();
  ASSERT_TRUE(views.has_value()) << "castle-P30 or Herz-Jesus-P25 photos missing";
  const SceneDescription& query = views->query;
  const QueryFrame whole = QueryFrameOf(query);
  const PlaceDatabaseOptions defaults;
  const FrameMatcher matcher(whole, defaults.frame_matching, defaults.frame_cells);
  const FrameMatch next = matcher.Match(views->stored.objects);
  const FrameMatch other = matcher.Match(views->unrelated.objects);
  const int next_inliers = GeometricInliers(next, query.image_size, defaults.geometry);
  const int other_inliers = GeometricInliers(other, query.image_size, defaults.geometry);
  std::printf("next view %d inliers of %zu, Herz-Jesus %d of %zu\n", next_inliers, next.points_query.size(),
              other_inliers, other.points_query.size());
  EXPECT_GE(next_inliers, 4 * defaults.geometry.min_inliers);
  EXPECT_LT(other_inliers, defaults.geometry.min_inliers);
}

TEST(FrameMatcher, AnEmptySceneMatchesNothing) {
  QueryFrame frame;
  frame.descriptors.create(0, 128, CV_8U);
  const FrameMatch match = FrameMatcher(frame, ObjectMatchOptions{}).Match({});
  EXPECT_TRUE(match.points_query.empty());
  EXPECT_TRUE(match.pairs.empty());
  EXPECT_EQ(match.other_objects_refound, 0);
}

}  // namespace
}  // namespace placerec
