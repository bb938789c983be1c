#include "core/places/frame_matcher.h"

#include <algorithm>
#include <optional>

namespace placerec {
namespace {

void AppendObject(QueryFrame& frame, const std::vector<cv::Point2f>& points, const cv::Mat& descriptors,
                  int object) {
  frame.points.insert(frame.points.end(), points.begin(), points.end());
  frame.descriptors.push_back(descriptors);
  frame.object_of_point.insert(frame.object_of_point.end(), points.size(), object);
  frame.object_sizes.push_back(static_cast<int>(points.size()));
}

std::vector<cv::Point2f> Positions(const std::vector<cv::KeyPoint>& keypoints) {
  std::vector<cv::Point2f> points;
  points.reserve(keypoints.size());
  for (const cv::KeyPoint& kp : keypoints) points.push_back(kp.pt);
  return points;
}

}  // namespace

QueryFrame QueryFrameOf(const SceneDescription& scene) {
  QueryFrame frame;
  frame.descriptors.create(0, kDescriptorLength, CV_8U);
  if (scene.keypoints.empty()) {
    for (std::size_t i = 0; i < scene.salient_objects.size(); ++i) {
      const SalientObject& o = scene.salient_objects[i];
      cv::Mat bytes;
      o.descriptors.convertTo(bytes, CV_8U);
      AppendObject(frame, Positions(o.keypoints), bytes, static_cast<int>(i));
    }
    return frame;
  }
  frame.points = Positions(scene.keypoints);
  scene.descriptors.convertTo(frame.descriptors, CV_8U);
  frame.object_of_point = scene.object_of_keypoint;
  frame.object_sizes.assign(scene.salient_objects.size(), 0);
  for (const int o : frame.object_of_point) {
    if (o >= 0) ++frame.object_sizes[static_cast<std::size_t>(o)];
  }
  return frame;
}

QueryFrame QueryFrameOf(std::span<const StoredObject> objects) {
  QueryFrame frame;
  frame.descriptors.create(0, kDescriptorLength, CV_8U);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    AppendObject(frame, objects[i].keypoints, objects[i].descriptors, static_cast<int>(i));
  }
  return frame;
}

FrameMatcher::FrameMatcher(const QueryFrame& frame, const ObjectMatchOptions& options,
                           const DescriptorCellsOptions& cells)
    : frame_(frame), options_(options), rows_(RowsOf(frame.descriptors)), cells_(rows_, cells) {}

FrameMatch FrameMatcher::Match(std::span<const StoredObject> other) const {
  FrameMatch result;
  const StackedDescriptors stacked(other);
  if (stacked.rows.rows() == 0 || rows_.rows() < 2) return result;
  std::vector<NearestTwo> nearest(static_cast<std::size_t>(stacked.rows.rows()));
  cells_.FindNearestTwo(stacked.rows, nearest);

  // Ratio-test survivors, then one stored row per query point: the closest.
  std::vector<cv::DMatch> passing;
  for (int r = 0; r < stacked.rows.rows(); ++r) {
    if (const std::optional<float> d = RatioTestDistance(nearest[static_cast<std::size_t>(r)], options_)) {
      passing.emplace_back(r, nearest[static_cast<std::size_t>(r)].nearest, *d);
    }
  }
  std::stable_sort(passing.begin(), passing.end(),
                   [](const cv::DMatch& a, const cv::DMatch& b) { return a.distance < b.distance; });
  std::vector<bool> point_used(frame_.points.size(), false);
  std::vector<int> refound(other.size(), 0);
  const std::size_t n_query_objects = frame_.object_sizes.size();
  std::vector<int> pair_count(n_query_objects * other.size(), 0);
  for (const cv::DMatch& m : passing) {
    const auto q = static_cast<std::size_t>(m.trainIdx);
    if (point_used[q]) continue;
    point_used[q] = true;
    const auto row = static_cast<std::size_t>(m.queryIdx);
    const int o = stacked.object_of_row[row];
    const int qo = frame_.object_of_point[q];
    result.points_query.push_back(frame_.points[q]);
    result.points_other.push_back(
        other[static_cast<std::size_t>(o)].keypoints[static_cast<std::size_t>(stacked.row_in_object[row])]);
    result.query_object.push_back(qo);
    result.other_object.push_back(o);
    ++refound[static_cast<std::size_t>(o)];
    if (qo >= 0) ++pair_count[static_cast<std::size_t>(qo) * other.size() + static_cast<std::size_t>(o)];
  }
  for (std::size_t o = 0; o < other.size(); ++o) {
    const int rows = other[o].descriptors.rows;
    if (PassesObjectThresholds(refound[o], rows, rows, options_)) ++result.other_objects_refound;
  }
  std::vector<int> other_sizes;
  other_sizes.reserve(other.size());
  for (const StoredObject& o : other) other_sizes.push_back(o.descriptors.rows);
  result.pairs = ChoosePairsOneToOne(pair_count, frame_.object_sizes, other_sizes, options_);
  return result;
}

}  // namespace placerec
