#include "core/segmentation/superpixel_graph.h"

#include <algorithm>
#include <cstdint>
#include <map>

namespace placerec {
namespace {

// Per-superpixel sums gathered in one pass over the label image.
struct NodeAccumulator {
  long pixels = 0;
  double sum_x = 0.0;
  double sum_y = 0.0;
  int min_x = INT32_MAX, min_y = INT32_MAX, max_x = -1, max_y = -1;
  MeanHsvAccumulator colour;
  bool touches_top = false;
  bool touches_bottom = false;
};

void AddBoundary(std::vector<std::map<int, int>>& boundaries, int a, int b) {
  if (a == b) return;
  ++boundaries[static_cast<std::size_t>(a)][b];
  ++boundaries[static_cast<std::size_t>(b)][a];
}

}  // namespace

SuperpixelGraph BuildSuperpixelGraph(const SuperpixelSegmentation& segmentation,
                                     const cv::Mat& cylinder,
                                     std::span<const cv::KeyPoint> keypoints,
                                     cv::Size image_size) {
  const cv::Mat& labels = segmentation.labels;
  const std::size_t count = static_cast<std::size_t>(segmentation.count);
  std::vector<NodeAccumulator> acc(count);
  std::vector<std::map<int, int>> boundaries(count);

  for (int y = 0; y < labels.rows; ++y) {
    const int* row = labels.ptr<int>(y);
    const int* next_row = y + 1 < labels.rows ? labels.ptr<int>(y + 1) : nullptr;
    const cv::Vec3f* colour_row = cylinder.ptr<cv::Vec3f>(y);
    for (int x = 0; x < labels.cols; ++x) {
      const int label = row[x];
      NodeAccumulator& a = acc[static_cast<std::size_t>(label)];
      ++a.pixels;
      a.sum_x += x;
      a.sum_y += y;
      a.min_x = std::min(a.min_x, x);
      a.max_x = std::max(a.max_x, x);
      a.min_y = std::min(a.min_y, y);
      a.max_y = std::max(a.max_y, y);
      a.colour.Add(colour_row[x]);
      if (y == 0) a.touches_top = true;
      if (y == labels.rows - 1) a.touches_bottom = true;
      if (x + 1 < labels.cols) AddBoundary(boundaries, label, row[x + 1]);
      if (next_row != nullptr) AddBoundary(boundaries, label, next_row[x]);
    }
  }

  // The segmentation may run at a reduced working resolution; areas and
  // positions are reported at full resolution so eq. (1) and (3) do not
  // depend on that choice.
  const double sx = static_cast<double>(image_size.width) / labels.cols;
  const double sy = static_cast<double>(image_size.height) / labels.rows;

  SuperpixelGraph graph;
  graph.image_size = image_size;
  graph.nodes.resize(count);
  graph.neighbors.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const NodeAccumulator& a = acc[i];
    Superpixel& node = graph.nodes[i];
    node.area = static_cast<double>(a.pixels) * sx * sy;
    node.mean_colour = a.colour.Mean();
    node.centroid = cv::Point2d((a.sum_x / a.pixels + 0.5) * sx, (a.sum_y / a.pixels + 0.5) * sy);
    const int x0 = static_cast<int>(a.min_x * sx);
    const int y0 = static_cast<int>(a.min_y * sy);
    const int x1 = std::min(image_size.width, static_cast<int>((a.max_x + 1) * sx + 0.5));
    const int y1 = std::min(image_size.height, static_cast<int>((a.max_y + 1) * sy + 0.5));
    node.bbox = cv::Rect(x0, y0, x1 - x0, y1 - y0);
    node.touches_top = a.touches_top;
    node.touches_bottom = a.touches_bottom;
    for (const auto& [other, length] : boundaries[i]) {
      graph.neighbors[i].push_back(Adjacency{other, length});
    }
  }

  graph.keypoint_node.reserve(keypoints.size());
  for (const cv::KeyPoint& kp : keypoints) {
    const int x = std::clamp(static_cast<int>(kp.pt.x / sx), 0, labels.cols - 1);
    const int y = std::clamp(static_cast<int>(kp.pt.y / sy), 0, labels.rows - 1);
    const int label = labels.at<int>(y, x);
    graph.keypoint_node.push_back(label);
    ++graph.nodes[static_cast<std::size_t>(label)].sift_count;
  }
  return graph;
}

}  // namespace placerec
