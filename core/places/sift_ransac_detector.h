// The plain SIFT loop detector a user could write with OpenCV alone: the
// strongest peer placerec is measured against (`placerec eval --baseline
// sift-ransac`), not part of the service.
//
//   SiftRansacDetector peer(SiftRansacOptions{});
//   std::optional<Loop> best = peer.Decide(features, RobotId{"r1"}, t);  // reads only
//   peer.Add(scene_id, RobotId{"r1"}, t, features);
//
// Every SIFT descriptor of every frame is stored. Each descriptor of the
// query frame looks up its two nearest neighbours among all earlier eligible
// frames (one FLANN randomised kd-forest over them), passes Lowe's ratio
// test and votes for the frame of its nearest neighbour; the top-voted frame
// is matched pairwise (brute force, ratio test) and verified with a RANSAC
// homography; the loop's score is the inlier count. Eligible: another
// robot's frames, or the same robot's at least min_time_gap_s earlier.
//
// Not thread-safe (one thread at a time).
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "core/place_types.h"
#include "core/sift.h"
#include "core/status.h"

namespace placerec {

struct SiftRansacOptions {
  double ratio = 0.8;            // Lowe's ratio test, in the vote and in the pairwise match
  int kd_trees = 4;              // FLANN randomised kd-trees over the eligible frames
  int checks = 64;               // FLANN leaves visited per query descriptor
  double ransac_threshold_px = 3.0;  // homography inlier distance
  int min_inliers = 8;           // fewer inliers report nothing (the score threshold is swept by the scorer)
  double min_time_gap_s = 60.0;  // same robot only, as in the place database

  Status Validate() const;
};

class SiftRansacDetector {
 public:
  explicit SiftRansacDetector(const SiftRansacOptions& options);

  // Stores every keypoint and descriptor of a frame.
  Status Add(SceneId scene, const RobotId& robot, double capture_time, const SiftFeatures& features);

  // The top-voted eligible frame verified by a homography, with the inlier
  // count as its score; nullopt when no frame is eligible, none gets a vote,
  // or fewer than min_inliers survive. Loop::pairs is empty.
  Result<std::optional<Loop>> Decide(const SiftFeatures& features, const RobotId& robot, double capture_time);

  std::size_t descriptors() const { return descriptors_; }
  std::size_t memory_bytes() const;

 private:
  struct Frame {
    SceneId scene;
    RobotId robot;
    double capture_time = 0.0;
    std::vector<cv::Point2f> points;
    cv::Mat descriptors;  // CV_32F
  };

  bool Eligible(const Frame& frame, const RobotId& robot, double capture_time) const;
  Result<int> TopVoted(const cv::Mat& query, const std::vector<int>& eligible) const;
  int HomographyInliers(const SiftFeatures& query, const Frame& frame) const;

  SiftRansacOptions options_;
  std::vector<Frame> frames_;
  std::size_t descriptors_ = 0;
};

}  // namespace placerec
