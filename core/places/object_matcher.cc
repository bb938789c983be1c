#include "core/places/object_matcher.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace placerec {
namespace {

// The ratio-test correspondences of every query row, in query row order.
std::vector<cv::DMatch> Correspondences(const DescriptorRows& query, const DescriptorRows& train,
                                        const ObjectMatchOptions& options) {
  std::vector<cv::DMatch> kept;
  if (query.rows() == 0 || train.rows() < 2) return kept;
  std::vector<NearestTwo> nearest(static_cast<std::size_t>(query.rows()));
  std::vector<int> nearest_query(options.mutual ? static_cast<std::size_t>(train.rows()) : 0);
  FindNearestTwo(query, train, nearest, nearest_query);
  for (int q = 0; q < query.rows(); ++q) {
    const NearestTwo& n = nearest[static_cast<std::size_t>(q)];
    const std::optional<float> distance = RatioTestDistance(n, options);
    if (!distance) continue;
    if (options.mutual && nearest_query[static_cast<std::size_t>(n.nearest)] != q) continue;
    kept.emplace_back(q, n.nearest, *distance);
  }
  return kept;
}

}  // namespace

// The distances are the float square roots OpenCV's BFMatcher reports
// (sqrtf of the exact squared sum), so every decision is the float
// matcher's bit for bit; that costs two square roots per query row, not one
// per pair.
std::optional<float> RatioTestDistance(const NearestTwo& n, const ObjectMatchOptions& options) {
  if (n.second_squared == NearestTwo::kNone) return std::nullopt;
  const float nearest = std::sqrt(static_cast<float>(n.nearest_squared));
  const float second = std::sqrt(static_cast<float>(n.second_squared));
  if (nearest >= options.ratio * second) return std::nullopt;
  if (options.max_distance > 0.0 && nearest > options.max_distance) return std::nullopt;
  return nearest;
}

bool PassesObjectThresholds(int correspondences, int rows_a, int rows_b, const ObjectMatchOptions& options) {
  const int smaller = std::min(rows_a, rows_b);
  return correspondences >= options.min_correspondences &&
         correspondences >= options.min_fraction * smaller;
}

std::vector<ObjectPair> ChoosePairsOneToOne(std::span<const int> count, std::span<const int> query_sizes,
                                            std::span<const int> other_sizes, const ObjectMatchOptions& options) {
  const std::size_t n_other = other_sizes.size();
  std::vector<ObjectPair> ranked;
  for (std::size_t ia = 0; ia < query_sizes.size(); ++ia) {
    for (std::size_t ib = 0; ib < n_other; ++ib) {
      const int n = count[ia * n_other + ib];
      if (PassesObjectThresholds(n, query_sizes[ia], other_sizes[ib], options)) {
        ranked.push_back(ObjectPair{static_cast<int>(ia), static_cast<int>(ib), n});
      }
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const ObjectPair& x, const ObjectPair& y) { return x.correspondences > y.correspondences; });
  std::vector<ObjectPair> chosen;
  std::vector<bool> used_query(query_sizes.size(), false);
  std::vector<bool> used_other(n_other, false);
  for (const ObjectPair& p : ranked) {
    const auto ia = static_cast<std::size_t>(p.query);
    const auto ib = static_cast<std::size_t>(p.other);
    if (used_query[ia] || used_other[ib]) continue;
    used_query[ia] = true;
    used_other[ib] = true;
    chosen.push_back(p);
  }
  return chosen;
}

Status ObjectMatchOptions::Validate() const {
  if (ratio <= 0.0 || ratio > 1.0) return InvalidArgumentError("match ratio must be in (0, 1]");
  if (min_correspondences < 1) return InvalidArgumentError("min_correspondences must be >= 1");
  if (max_distance < 0.0) return InvalidArgumentError("max_distance must be >= 0");
  if (min_fraction < 0.0 || min_fraction > 1.0) {
    return InvalidArgumentError("min_fraction must be in [0, 1]");
  }
  return Status::Ok();
}

std::vector<cv::DMatch> RatioTestMatches(const cv::Mat& query, const cv::Mat& train,
                                         const ObjectMatchOptions& options) {
  return Correspondences(RowsOf(query), RowsOf(train), options);
}

int ObjectCorrespondences(const StoredObject& a, const StoredObject& b,
                          const ObjectMatchOptions& options) {
  return ObjectCorrespondences(RowsOf(a.descriptors), RowsOf(b.descriptors), options);
}

int ObjectCorrespondences(const DescriptorRows& a, const DescriptorRows& b, const ObjectMatchOptions& options) {
  const int n = static_cast<int>(Correspondences(a, b, options).size());
  return PassesObjectThresholds(n, a.rows(), b.rows(), options) ? n : 0;
}

StackedDescriptors::StackedDescriptors(std::span<const StoredObject> objects) {
  std::size_t total = 0;
  for (const StoredObject& o : objects) total += static_cast<std::size_t>(o.descriptors.rows);
  object_of_row.reserve(total);
  row_in_object.reserve(total);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const cv::Mat& d = objects[i].descriptors;
    rows.Append(d);
    for (int r = 0; r < d.rows; ++r) {
      object_of_row.push_back(static_cast<int>(i));
      row_in_object.push_back(r);
    }
  }
}

SceneMatcher::SceneMatcher(std::span<const StoredObject> query, const ObjectMatchOptions& options)
    : query_(query), options_(options), stacked_(query) {}

SceneMatch SceneMatcher::Match(std::span<const StoredObject> other) const {
  SceneMatch result;
  const StackedDescriptors stacked_other(other);
  const std::vector<cv::DMatch> matches = Correspondences(stacked_.rows, stacked_other.rows, options_);

  // Correspondences per object pair in a flat table (scenes hold tens of
  // objects), index query object * |other| + other object.
  const std::size_t n_other = other.size();
  const auto pair_of = [&](const cv::DMatch& m) {
    return static_cast<std::size_t>(stacked_.object_of_row[static_cast<std::size_t>(m.queryIdx)]) * n_other +
           static_cast<std::size_t>(stacked_other.object_of_row[static_cast<std::size_t>(m.trainIdx)]);
  };
  std::vector<int> count(query_.size() * n_other, 0);
  for (const cv::DMatch& m : matches) ++count[pair_of(m)];

  std::vector<int> query_sizes, other_sizes;
  for (const StoredObject& o : query_) query_sizes.push_back(o.descriptors.rows);
  for (const StoredObject& o : other) other_sizes.push_back(o.descriptors.rows);
  result.pairs = ChoosePairsOneToOne(count, query_sizes, other_sizes, options_);
  std::vector<int> chosen_slot(count.size(), -1);  // pair -> its position in result.pairs
  for (std::size_t i = 0; i < result.pairs.size(); ++i) {
    const ObjectPair& p = result.pairs[i];
    chosen_slot[static_cast<std::size_t>(p.query) * n_other + static_cast<std::size_t>(p.other)] = static_cast<int>(i);
  }

  // The chosen pairs' keypoints, pair by pair in result order and in query
  // row order within a pair (the order the geometric check sees them in).
  std::vector<std::size_t> next(result.pairs.size() + 1, 0);
  for (const cv::DMatch& m : matches) {
    if (const int slot = chosen_slot[pair_of(m)]; slot >= 0) ++next[static_cast<std::size_t>(slot) + 1];
  }
  for (std::size_t s = 1; s < next.size(); ++s) next[s] += next[s - 1];
  result.points_query.resize(next.back());
  result.points_other.resize(next.back());
  for (const cv::DMatch& m : matches) {
    const int slot = chosen_slot[pair_of(m)];
    if (slot < 0) continue;
    const std::size_t at = next[static_cast<std::size_t>(slot)]++;
    const auto qa = static_cast<std::size_t>(m.queryIdx);
    const auto tb = static_cast<std::size_t>(m.trainIdx);
    result.points_query[at] = query_[static_cast<std::size_t>(stacked_.object_of_row[qa])]
                                  .keypoints[static_cast<std::size_t>(stacked_.row_in_object[qa])];
    result.points_other[at] = other[static_cast<std::size_t>(stacked_other.object_of_row[tb])]
                                  .keypoints[static_cast<std::size_t>(stacked_other.row_in_object[tb])];
  }
  return result;
}

SceneMatch MatchSceneObjects(std::span<const StoredObject> a, std::span<const StoredObject> b,
                             const ObjectMatchOptions& options) {
  return SceneMatcher(a, options).Match(b);
}

}  // namespace placerec
