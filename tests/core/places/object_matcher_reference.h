// The object matcher as it was before the integer kernel: OpenCV's BFMatcher
// (float L2, knnMatch k = 2) on both scenes' descriptors converted to float
// on every call, correspondences grouped per object pair in a std::map. The
// tests check the new matcher against it, the matcher benchmark times both.
//
//   SceneMatch expected = reference::MatchSceneObjects(a.objects, b.objects, options);
//
// Thread-safe (pure functions).
#pragma once

#include <algorithm>
#include <map>
#include <span>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/places/object_matcher.h"

namespace placerec::reference {

inline cv::Mat AsFloat(const cv::Mat& descriptors) {
  if (descriptors.type() == CV_32F) return descriptors;
  cv::Mat f;
  descriptors.convertTo(f, CV_32F);
  return f;
}

// Nearest neighbour of each query row in train (for the mutual check).
inline std::vector<int> NearestRows(const cv::Mat& query, const cv::Mat& train) {
  std::vector<cv::DMatch> matches;
  cv::BFMatcher(cv::NORM_L2).match(query, train, matches);
  std::vector<int> nearest(static_cast<std::size_t>(query.rows), -1);
  for (const cv::DMatch& m : matches) nearest[static_cast<std::size_t>(m.queryIdx)] = m.trainIdx;
  return nearest;
}

inline std::vector<cv::DMatch> RatioTestMatches(const cv::Mat& query, const cv::Mat& train,
                                                const ObjectMatchOptions& options) {
  std::vector<cv::DMatch> kept;
  if (query.rows == 0 || train.rows < 2) return kept;
  const cv::Mat q = AsFloat(query);
  const cv::Mat t = AsFloat(train);
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(q, t, knn, 2);
  for (const std::vector<cv::DMatch>& pair : knn) {
    if (pair.size() != 2 || pair[0].distance >= options.ratio * pair[1].distance) continue;
    if (options.max_distance > 0.0 && pair[0].distance > options.max_distance) continue;
    kept.push_back(pair[0]);
  }
  if (!options.mutual || kept.empty()) return kept;
  const std::vector<int> back = NearestRows(t, q);
  std::erase_if(kept, [&](const cv::DMatch& m) { return back[static_cast<std::size_t>(m.trainIdx)] != m.queryIdx; });
  return kept;
}

inline bool PassesThresholds(int correspondences, int rows_a, int rows_b, const ObjectMatchOptions& options) {
  const int smaller = std::min(rows_a, rows_b);
  return correspondences >= options.min_correspondences && correspondences >= options.min_fraction * smaller;
}

inline int ObjectCorrespondences(const StoredObject& a, const StoredObject& b, const ObjectMatchOptions& options) {
  const int n = static_cast<int>(reference::RatioTestMatches(a.descriptors, b.descriptors, options).size());
  return reference::PassesThresholds(n, a.descriptors.rows, b.descriptors.rows, options) ? n : 0;
}

struct Stacked {
  cv::Mat descriptors;  // CV_32F
  std::vector<int> object_of_row;
  std::vector<int> row_in_object;
};

inline Stacked Stack(std::span<const StoredObject> objects) {
  Stacked s;
  int rows = 0;
  for (const StoredObject& o : objects) rows += o.descriptors.rows;
  s.descriptors.create(rows, 128, CV_32F);
  int row = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const cv::Mat& d = objects[i].descriptors;
    if (d.rows == 0) continue;
    d.convertTo(s.descriptors.rowRange(row, row + d.rows), CV_32F);
    for (int r = 0; r < d.rows; ++r) {
      s.object_of_row.push_back(static_cast<int>(i));
      s.row_in_object.push_back(r);
    }
    row += d.rows;
  }
  return s;
}

inline SceneMatch MatchSceneObjects(std::span<const StoredObject> a, std::span<const StoredObject> b,
                                    const ObjectMatchOptions& options) {
  SceneMatch result;
  const Stacked sa = Stack(a);
  const Stacked sb = Stack(b);
  const std::vector<cv::DMatch> matches = reference::RatioTestMatches(sa.descriptors, sb.descriptors, options);
  std::map<std::pair<int, int>, std::vector<const cv::DMatch*>> by_pair;
  for (const cv::DMatch& m : matches) {
    by_pair[{sa.object_of_row[static_cast<std::size_t>(m.queryIdx)],
             sb.object_of_row[static_cast<std::size_t>(m.trainIdx)]}]
        .push_back(&m);
  }
  std::vector<std::pair<std::pair<int, int>, int>> ranked;
  for (const auto& [pair, list] : by_pair) {
    const int n = static_cast<int>(list.size());
    if (reference::PassesThresholds(n, a[static_cast<std::size_t>(pair.first)].descriptors.rows,
                         b[static_cast<std::size_t>(pair.second)].descriptors.rows, options)) {
      ranked.push_back({pair, n});
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  std::vector<bool> used_a(a.size(), false);
  std::vector<bool> used_b(b.size(), false);
  for (const auto& [pair, n] : ranked) {
    const auto [ia, ib] = pair;
    if (used_a[static_cast<std::size_t>(ia)] || used_b[static_cast<std::size_t>(ib)]) continue;
    used_a[static_cast<std::size_t>(ia)] = true;
    used_b[static_cast<std::size_t>(ib)] = true;
    result.pairs.push_back(ObjectPair{ia, ib, n});
    const StoredObject& oa = a[static_cast<std::size_t>(ia)];
    const StoredObject& ob = b[static_cast<std::size_t>(ib)];
    for (const cv::DMatch* m : by_pair[pair]) {
      result.points_query.push_back(
          oa.keypoints[static_cast<std::size_t>(sa.row_in_object[static_cast<std::size_t>(m->queryIdx)])]);
      result.points_other.push_back(
          ob.keypoints[static_cast<std::size_t>(sb.row_in_object[static_cast<std::size_t>(m->trainIdx)])]);
    }
  }
  return result;
}

}  // namespace placerec::reference
