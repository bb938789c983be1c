#include "core/segmentation/felzenszwalb.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace placerec {
namespace {

// Edge weights are quantised to this many steps per grey level for the
// counting sort; the thresholds themselves use the exact weights.
constexpr float kStepsPerLevel = 64.0f;

struct Edge {
  int a = 0;
  int b = 0;
  float weight = 0.0f;
};

// Disjoint-set forest with union by rank and path halving, tracking each
// component's size (|C|) and merge threshold (Int(C) + k/|C|).
class Components {
 public:
  Components(int n, float k)
      : parent_(static_cast<std::size_t>(n)), rank_(static_cast<std::size_t>(n), 0),
        size_(static_cast<std::size_t>(n), 1), threshold_(static_cast<std::size_t>(n), k) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int Find(int v) {
    while (parent_[At(v)] != v) {
      parent_[At(v)] = parent_[At(parent_[At(v)])];
      v = parent_[At(v)];
    }
    return v;
  }
  // Joins two roots; returns the new root.
  int Join(int a, int b) {
    if (rank_[At(a)] < rank_[At(b)]) std::swap(a, b);
    parent_[At(b)] = a;
    size_[At(a)] += size_[At(b)];
    if (rank_[At(a)] == rank_[At(b)]) ++rank_[At(a)];
    return a;
  }
  int size(int root) const { return size_[At(root)]; }
  float threshold(int root) const { return threshold_[At(root)]; }
  void set_threshold(int root, float t) { threshold_[At(root)] = t; }

 private:
  static std::size_t At(int v) { return static_cast<std::size_t>(v); }
  std::vector<int> parent_;
  std::vector<std::uint8_t> rank_;
  std::vector<int> size_;
  std::vector<float> threshold_;
};

float ColourDistance(const cv::Vec3f& p, const cv::Vec3f& q) {
  const cv::Vec3f d = p - q;
  return std::sqrt(d.dot(d));
}

// Each pixel to its right and lower neighbours, and when eight_connected to
// its lower-right and upper-right ones too, as in [22]'s code.
std::vector<Edge> BuildEdges(const cv::Mat& smoothed, bool eight_connected) {
  const int w = smoothed.cols;
  const int h = smoothed.rows;
  std::vector<Edge> edges;
  edges.reserve(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * (eight_connected ? 4 : 2));
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* row = smoothed.ptr<cv::Vec3f>(y);
    const cv::Vec3f* below = y + 1 < h ? smoothed.ptr<cv::Vec3f>(y + 1) : nullptr;
    const cv::Vec3f* above = y > 0 ? smoothed.ptr<cv::Vec3f>(y - 1) : nullptr;
    for (int x = 0; x < w; ++x) {
      const int p = y * w + x;
      if (x + 1 < w) edges.push_back({p, p + 1, ColourDistance(row[x], row[x + 1])});
      if (below != nullptr) {
        edges.push_back({p, p + w, ColourDistance(row[x], below[x])});
        if (eight_connected && x + 1 < w) {
          edges.push_back({p, p + w + 1, ColourDistance(row[x], below[x + 1])});
        }
      }
      if (eight_connected && above != nullptr && x + 1 < w) {
        edges.push_back({p, p - w + 1, ColourDistance(row[x], above[x + 1])});
      }
    }
  }
  return edges;
}

// Counting sort by quantised weight: O(E + buckets), stable.
std::vector<Edge> SortByWeight(const std::vector<Edge>& edges) {
  float max_weight = 0.0f;
  for (const Edge& e : edges) max_weight = std::max(max_weight, e.weight);
  const std::size_t buckets = static_cast<std::size_t>(max_weight * kStepsPerLevel) + 2;
  std::vector<std::uint32_t> start(buckets + 1, 0);
  for (const Edge& e : edges) ++start[static_cast<std::size_t>(e.weight * kStepsPerLevel) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<Edge> sorted(edges.size());
  for (const Edge& e : edges) sorted[start[static_cast<std::size_t>(e.weight * kStepsPerLevel)]++] = e;
  return sorted;
}

// Labels 0..count-1 in raster order of first appearance.
int WriteLabels(Components& components, int width, int height, cv::Mat& labels) {
  labels.create(height, width, CV_32S);
  std::vector<int> label_of_root(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), -1);
  int count = 0;
  for (int y = 0; y < height; ++y) {
    int* out = labels.ptr<int>(y);
    for (int x = 0; x < width; ++x) {
      int& label = label_of_root[static_cast<std::size_t>(components.Find(y * width + x))];
      if (label < 0) label = count++;
      out[x] = label;
    }
  }
  return count;
}

}  // namespace

int FelzenszwalbSegment(const cv::Mat& bgr, const FelzenszwalbParams& params, cv::Mat& labels) {
  cv::Mat smoothed;
  bgr.convertTo(smoothed, CV_32FC3);
  if (params.sigma > 0.0) cv::GaussianBlur(smoothed, smoothed, cv::Size(0, 0), params.sigma);
  const std::vector<Edge> edges = SortByWeight(BuildEdges(smoothed, params.eight_connected));

  Components components(bgr.rows * bgr.cols, params.k);
  std::vector<bool> merged(edges.size(), false);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const Edge& e = edges[i];
    const int a = components.Find(e.a);
    const int b = components.Find(e.b);
    if (a == b || e.weight > components.threshold(a) || e.weight > components.threshold(b)) continue;
    const int root = components.Join(a, b);
    // Int(C) is the largest MST edge inside C: this one, as edges come sorted.
    components.set_threshold(root, e.weight + params.k / static_cast<float>(components.size(root)));
    merged[i] = true;
  }
  // Post-processing of [22]: merge components smaller than min_size along
  // the remaining edges, lightest first.
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (merged[i]) continue;
    const int a = components.Find(edges[i].a);
    const int b = components.Find(edges[i].b);
    if (a != b && (components.size(a) < params.min_size || components.size(b) < params.min_size)) {
      components.Join(a, b);
    }
  }
  return WriteLabels(components, bgr.cols, bgr.rows, labels);
}

}  // namespace placerec
