// The paper's baseline (Fig. 6): a database of every SIFT descriptor of every
// frame, searched with OpenCV FLANN, answering the same question as the
// place database: is this frame a place seen before, and which?
//
//   SiftDatabase db(SiftDatabaseOptions{});
//   Result<std::vector<Loop>> loops = db.Decide(descriptors, RobotId{"r1"}, t);  // reads only
//   db.Add(scene_id, RobotId{"r1"}, t, descriptors);
//
// Used only for comparison; not thread-safe (one thread at a time).
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "core/place_types.h"
#include "core/status.h"

namespace placerec {

struct SiftDatabaseOptions {
  double ratio = 0.8;           // Lowe's ratio test on the two nearest stored descriptors
  // Take the second neighbour of the ratio test from another scene than the
  // nearest: when a place is stored several times its two nearest
  // descriptors are often the same point in two frames, which the plain
  // test rejects (on castle-P30 and Herz-Jesus-P25 the figures are the same
  // either way; it matters as the database grows).
  bool ratio_across_scenes = true;
  int neighbours = 8;           // neighbours searched for that second one
  int kd_trees = 4;             // FLANN randomised kd-trees
  int checks = 64;              // FLANN leaves visited per query descriptor
  // A stored scene is a candidate when this fraction of the query's
  // descriptors find their ratio-test match in it.
  double min_matched_fraction = 0.05;
  int min_matches = 20;         // and at least this many
  double min_time_gap_s = 60.0; // same robot only, as in the place database
  int max_results = 10;         // loops returned, best first

  Status Validate() const;
};

class SiftDatabase {
 public:
  explicit SiftDatabase(const SiftDatabaseOptions& options);
  ~SiftDatabase();

  // Stores every descriptor of a frame (CV_32F or CV_8U, 128 columns).
  // The FLANN index is rebuilt lazily on the next query.
  Status Add(SceneId scene, const RobotId& robot, double capture_time, const cv::Mat& descriptors);

  // The stored scenes that pass the thresholds for a frame taken by `robot`
  // at `capture_time`, ranked by score (the fraction of the query's
  // descriptors matched in the scene); same-robot scenes closer than
  // min_time_gap_s are left out. Loop::pairs is empty (no objects here).
  Result<std::vector<Loop>> Decide(const cv::Mat& descriptors, const RobotId& robot,
                                   double capture_time);
  // The same ranking with no time gap and no robot: a read-only query.
  Result<std::vector<Loop>> Query(const cv::Mat& descriptors, int max_results);

  std::size_t scenes() const;
  std::size_t descriptors() const;
  std::size_t memory_bytes() const;  // descriptors and index, approximate

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace placerec
