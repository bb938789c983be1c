// Object matching: two objects match when enough of their SIFT descriptors
// correspond under Lowe's ratio test [2].
//
//   SceneMatcher matcher(scene_c.objects, options);  // c prepared once
//   for (const StoredScene& m : candidates) {
//     SceneMatch match = matcher.Match(m.objects);
//     for (const ObjectPair& p : match.pairs) ...   // one-to-one, most correspondences first
//   }
//
// Nearest neighbours are exact integer squared distances on the CV_8U
// descriptors (core/places/descriptor_distance.h): the same correspondences as
// OpenCV's BFMatcher on the descriptors as floats.
//
// Thread-safe: the functions are pure, and SceneMatcher::Match is const and
// uses only its own locals, so one matcher may serve many threads.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "core/place_types.h"
#include "core/places/descriptor_distance.h"
#include "core/status.h"

namespace placerec {

struct ObjectMatchOptions {
  // Lowe's ratio: nearest / second nearest distance must be below this
  // (0.8 is Lowe's own choice [2]).
  double ratio = 0.8;
  // Largest L2 distance of a correspondence (SIFT bins 0..255, unit norm
  // 512). Measured on the Strecha photos: 90% of the correspondences that
  // the ground-truth epipolar geometry confirms are closer than 150-180,
  // while 90-95% of unrelated images' nearest neighbours are farther, so
  // this removes most chance matches the ratio test lets through in small
  // sets. 0 disables it.
  double max_distance = 180.0;
  // Keep only correspondences that are each other's nearest neighbour in
  // both directions as well (measured off by default: README "Matching").
  bool mutual = false;
  // Fewest correspondences for two objects to match. With max_distance
  // cutting chance matches, 3 is enough (chosen on castle-P30 and tour with
  // placerec eval: 5 found no loop at all; README "Loop closing").
  int min_correspondences = 3;
  // Fewest correspondences as a fraction of the smaller object's descriptors.
  double min_fraction = 0.02;

  Status Validate() const;
};

// Lowe's ratio test [2] and the distance cut on one query row's two nearest
// neighbours: the nearest L2 distance when it passes.
std::optional<float> RatioTestDistance(const NearestTwo& nearest, const ObjectMatchOptions& options);

// Whether `correspondences` between objects of rows_a and rows_b
// descriptors make a match (min_correspondences, min_fraction of the smaller).
bool PassesObjectThresholds(int correspondences, int rows_a, int rows_b, const ObjectMatchOptions& options);

// The object pairs whose correspondence counts pass the thresholds, chosen
// greedily one to one, most correspondences first (equal counts: lower
// query object, then lower other object). count[q * other_sizes.size() + o]
// holds the correspondences of query object q with other object o.
std::vector<ObjectPair> ChoosePairsOneToOne(std::span<const int> count, std::span<const int> query_sizes,
                                            std::span<const int> other_sizes, const ObjectMatchOptions& options);

// The ratio-test correspondences of `query` (rows) in `train`, as (query row,
// train row) pairs with their L2 distance, in query row order. Both CV_8U
// with 128 columns; fewer than two train rows give none (the ratio test
// needs a second neighbour).
std::vector<cv::DMatch> RatioTestMatches(const cv::Mat& query, const cv::Mat& train,
                                         const ObjectMatchOptions& options);

// How well two single objects match: correspondences of a's descriptors in
// b's, 0 when below min_correspondences or min_fraction.
int ObjectCorrespondences(const StoredObject& a, const StoredObject& b,
                          const ObjectMatchOptions& options);
// The same with both objects' descriptors as rows, for one object verified
// against many (its rows made once).
int ObjectCorrespondences(const DescriptorRows& a, const DescriptorRows& b, const ObjectMatchOptions& options);

struct SceneMatch {
  std::vector<ObjectPair> pairs;
  // Keypoint positions of the correspondences inside the chosen pairs:
  // points_query[i] in scene a matches points_other[i] in scene b.
  std::vector<cv::Point2f> points_query;
  std::vector<cv::Point2f> points_other;
};

// Every descriptor of a list of objects, stacked object by object.
struct StackedDescriptors {
  explicit StackedDescriptors(std::span<const StoredObject> objects);

  DescriptorRows rows;
  std::vector<int> object_of_row;  // row -> index of its object in the list
  std::vector<int> row_in_object;  // row -> row in that object's descriptors
};

// Every object of one scene against every object of another, done as one
// descriptor matching of all of the query scene's descriptors against all of
// the other's (so the ratio test runs against the whole other scene), then
// the correspondences are counted per object pair and the pairs chosen one
// to one, most correspondences first (Section III.C step 5 compares O_c with
// O_m this way). The query scene's descriptors are stacked and widened once,
// for all the scenes it is matched with; the objects must outlive the matcher.
class SceneMatcher {
 public:
  SceneMatcher(std::span<const StoredObject> query, const ObjectMatchOptions& options);

  SceneMatch Match(std::span<const StoredObject> other) const;

 private:
  std::span<const StoredObject> query_;
  ObjectMatchOptions options_;
  StackedDescriptors stacked_;  // query_'s descriptors
};

// One scene against one other: SceneMatcher(a, options).Match(b).
SceneMatch MatchSceneObjects(std::span<const StoredObject> a, std::span<const StoredObject> b,
                             const ObjectMatchOptions& options);

}  // namespace placerec
