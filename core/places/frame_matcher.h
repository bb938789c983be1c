// Step 5 against the whole query frame: a candidate scene's stored objects
// matched with every SIFT descriptor of the current frame.
//
//   QueryFrame frame = QueryFrameOf(scene_description);
//   FrameMatcher matcher(frame, options, cells);        // c prepared once
//   for (const StoredScene& m : candidates) {
//     FrameMatch match = matcher.Match(m.objects);      // correspondences m -> c
//     ...                                               // geometry on match.points_*
//   }
//
// Only what is stored must be reduced: Section III.A keeps the descriptors
// of the salient objects (about 30% of a frame's), and that is what the
// database holds of every earlier scene m. The current frame c has all of
// its own descriptors at hand when it is decided, so each stored descriptor
// of m looks for its two nearest neighbours among all of c's and Lowe's
// ratio test [2] runs against the whole frame. A correspondence no longer
// needs both of its ends inside salient objects (of the correspondences the
// ground truth confirms, only about 20% do), only its stored end.
//
// The nearest neighbours come from cells of the frame's descriptors
// (core/places/descriptor_cells.h): approximate for frames of
// cells.exact_below rows or more, exact below.
//
// Thread-safe: Match is const and uses only its own locals.
#pragma once

#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "core/places/descriptor_cells.h"
#include "core/places/descriptor_distance.h"
#include "core/places/object_matcher.h"
#include "core/place_types.h"
#include "core/scene.h"

namespace placerec {

// The query side of step 5: every keypoint of the current frame.
struct QueryFrame {
  std::vector<cv::Point2f> points;      // keypoint positions, full resolution
  cv::Mat descriptors;                  // CV_8U, one 128-byte row per point
  std::vector<int> object_of_point;     // the salient object holding the point, or -1
  std::vector<int> object_sizes;        // descriptors per salient object
};

// The frame's every keypoint when the description holds them
// (SceneDescription::keypoints); otherwise, for descriptions made without
// them, the salient objects' keypoints only.
QueryFrame QueryFrameOf(const SceneDescription& scene);

// The stored objects of a scene as a query frame (their keypoints only).
QueryFrame QueryFrameOf(std::span<const StoredObject> objects);

struct FrameMatch {
  // One correspondence per entry, each query point used at most once (the
  // closest stored descriptor keeps it): points_query[i] in c matches
  // points_other[i] in m; closest descriptors first.
  std::vector<cv::Point2f> points_query;
  std::vector<cv::Point2f> points_other;
  std::vector<int> query_object;  // per correspondence: c's salient object, or -1
  std::vector<int> other_object;  // per correspondence: m's object
  // The object pairs (c's object, m's object) that pass the object match
  // thresholds, chosen one to one, most correspondences first.
  std::vector<ObjectPair> pairs;
  // Objects of m with enough correspondences anywhere in c to count as
  // re-found (options.min_correspondences and min_fraction of their size).
  int other_objects_refound = 0;
};

class FrameMatcher {
 public:
  // `frame` must outlive the matcher.
  FrameMatcher(const QueryFrame& frame, const ObjectMatchOptions& options,
               const DescriptorCellsOptions& cells = DescriptorCellsOptions{});
  FrameMatcher(const FrameMatcher&) = delete;  // cells_ points into rows_
  FrameMatcher& operator=(const FrameMatcher&) = delete;

  FrameMatch Match(std::span<const StoredObject> other) const;

 private:
  const QueryFrame& frame_;
  ObjectMatchOptions options_;
  DescriptorRows rows_;   // frame_'s descriptors, widened once
  DescriptorCells cells_;  // over rows_
};

}  // namespace placerec
