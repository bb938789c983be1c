#include "core/places/sift_ransac_detector.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>

namespace placerec {

Status SiftRansacOptions::Validate() const {
  if (ratio <= 0.0 || ratio > 1.0) return InvalidArgumentError("sift-ransac ratio must be in (0, 1]");
  if (kd_trees < 1 || checks < 1) return InvalidArgumentError("sift-ransac kd_trees and checks must be >= 1");
  if (ransac_threshold_px <= 0.0) return InvalidArgumentError("sift-ransac ransac_threshold_px must be > 0");
  if (min_inliers < 4) return InvalidArgumentError("sift-ransac min_inliers must be >= 4 (a homography)");
  if (!(min_time_gap_s >= 0.0)) return InvalidArgumentError("sift-ransac min_time_gap_s must be >= 0");
  return Status::Ok();
}

SiftRansacDetector::SiftRansacDetector(const SiftRansacOptions& options) : options_(options) {}

Status SiftRansacDetector::Add(SceneId scene, const RobotId& robot, double capture_time,
                               const SiftFeatures& features) {
  Frame frame{scene, robot, capture_time, {}, {}};
  frame.points.reserve(features.keypoints.size());
  for (const cv::KeyPoint& kp : features.keypoints) frame.points.push_back(kp.pt);
  features.descriptors.convertTo(frame.descriptors, CV_32F);
  descriptors_ += static_cast<std::size_t>(frame.descriptors.rows);
  frames_.push_back(std::move(frame));
  return Status::Ok();
}

bool SiftRansacDetector::Eligible(const Frame& frame, const RobotId& robot, double capture_time) const {
  return frame.robot != robot || capture_time - frame.capture_time >= options_.min_time_gap_s;
}

// The eligible frame that the most ratio-test nearest neighbours of the
// query's descriptors fall in (one kd-forest over every eligible frame's
// descriptors, built for this query), or -1 when none gets a vote.
Result<int> SiftRansacDetector::TopVoted(const cv::Mat& query, const std::vector<int>& eligible) const {
  cv::Mat stacked;
  std::vector<int> frame_of_row;
  for (const int f : eligible) {
    stacked.push_back(frames_[static_cast<std::size_t>(f)].descriptors);
    frame_of_row.insert(frame_of_row.end(), static_cast<std::size_t>(frames_[static_cast<std::size_t>(f)].descriptors.rows), f);
  }
  if (stacked.rows < 2 || query.rows == 0) return -1;
  cv::Mat indices, dists;
  try {
    cv::flann::Index index(stacked, cv::flann::KDTreeIndexParams(options_.kd_trees));
    index.knnSearch(query, indices, dists, 2, cv::flann::SearchParams(options_.checks));
  } catch (const cv::Exception& e) {
    return InternalError(std::string("FLANN search failed: ") + e.what());
  }
  // FLANN's L2 distances are squared: the ratio test compares their roots.
  const double ratio_squared = options_.ratio * options_.ratio;
  std::map<int, int> votes;
  for (int r = 0; r < query.rows; ++r) {
    const int nearest = indices.at<int>(r, 0);
    if (nearest < 0 || indices.at<int>(r, 1) < 0) continue;
    if (dists.at<float>(r, 0) >= ratio_squared * dists.at<float>(r, 1)) continue;
    ++votes[frame_of_row[static_cast<std::size_t>(nearest)]];
  }
  int best = -1;
  int best_votes = 0;
  for (const auto& [frame, n] : votes) {
    if (n > best_votes) {
      best = frame;
      best_votes = n;
    }
  }
  return best;
}

// Brute-force ratio-test matches of the query in the frame, verified by a
// RANSAC homography: the inlier count (0 when no model is found).
int SiftRansacDetector::HomographyInliers(const SiftFeatures& query, const Frame& frame) const {
  if (frame.descriptors.rows < 2) return 0;
  std::vector<cv::Point2f> from, to;
  try {
    cv::Mat query_float;
    query.descriptors.convertTo(query_float, CV_32F);
    std::vector<std::vector<cv::DMatch>> knn;
    cv::BFMatcher(cv::NORM_L2).knnMatch(query_float, frame.descriptors, knn, 2);
    for (const std::vector<cv::DMatch>& m : knn) {
      if (m.size() < 2 || m[0].distance >= options_.ratio * m[1].distance) continue;
      from.push_back(query.keypoints[static_cast<std::size_t>(m[0].queryIdx)].pt);
      to.push_back(frame.points[static_cast<std::size_t>(m[0].trainIdx)]);
    }
    if (static_cast<int>(from.size()) < options_.min_inliers) return 0;
    cv::Mat mask;
    const cv::Mat h = cv::findHomography(from, to, cv::RANSAC, options_.ransac_threshold_px, mask);
    return h.empty() || mask.empty() ? 0 : cv::countNonZero(mask);
  } catch (const cv::Exception&) {
    return 0;  // degenerate point sets: no homography
  }
}

Result<std::optional<Loop>> SiftRansacDetector::Decide(const SiftFeatures& features, const RobotId& robot,
                                                       double capture_time) {
  std::vector<int> eligible;
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    if (Eligible(frames_[f], robot, capture_time)) eligible.push_back(static_cast<int>(f));
  }
  if (eligible.empty()) return std::optional<Loop>();
  cv::Mat query;
  features.descriptors.convertTo(query, CV_32F);
  Result<int> top = TopVoted(query, eligible);
  if (!top.ok()) return top.status();
  if (*top < 0) return std::optional<Loop>();
  const Frame& frame = frames_[static_cast<std::size_t>(*top)];
  const int inliers = HomographyInliers(features, frame);
  if (inliers < options_.min_inliers) return std::optional<Loop>();
  return std::optional<Loop>(Loop{frame.scene, frame.robot, frame.capture_time, static_cast<double>(inliers), {}, inliers});
}

std::size_t SiftRansacDetector::memory_bytes() const {
  std::size_t bytes = 0;
  for (const Frame& f : frames_) {
    bytes += f.descriptors.total() * f.descriptors.elemSize() + f.points.size() * sizeof(cv::Point2f) + sizeof(Frame);
  }
  return bytes;
}

}  // namespace placerec
