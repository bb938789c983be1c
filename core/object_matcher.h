// Object matching: two objects match when enough of their SIFT descriptors
// correspond under Lowe's ratio test [2].
//
//   SceneMatch m = MatchSceneObjects(scene_c.objects, scene_m.objects, options);
//   for (const ObjectPair& p : m.pairs) ...   // one-to-one, most correspondences first
//
// Thread-safe (pure functions; OpenCV's matcher is created per call).
#pragma once

#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "core/place_types.h"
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

// The ratio-test correspondences of `query` (rows) in `train`, as (query row,
// train row) pairs. Both CV_8U or CV_32F with 128 columns; fewer than two
// train rows give none (the ratio test needs a second neighbour).
std::vector<cv::DMatch> RatioTestMatches(const cv::Mat& query, const cv::Mat& train,
                                         const ObjectMatchOptions& options);

// How well two single objects match: correspondences of a's descriptors in
// b's, 0 when below min_correspondences or min_fraction.
int ObjectCorrespondences(const StoredObject& a, const StoredObject& b,
                          const ObjectMatchOptions& options);

// Every object of one scene against every object of another, done as one
// descriptor matching of all of a's descriptors against all of b's (so the
// ratio test runs against the whole other scene), then the correspondences
// are counted per object pair and the pairs chosen one-to-one, most
// correspondences first.
struct SceneMatch {
  std::vector<ObjectPair> pairs;
  // Keypoint positions of the correspondences inside the chosen pairs:
  // points_query[i] in scene a matches points_other[i] in scene b.
  std::vector<cv::Point2f> points_query;
  std::vector<cv::Point2f> points_other;
};
SceneMatch MatchSceneObjects(std::span<const StoredObject> a, std::span<const StoredObject> b,
                             const ObjectMatchOptions& options);

}  // namespace placerec
