// The superpixel graph G = (V, E) of Section II.B: one vertex per superpixel,
// an edge between superpixels that touch (4-neighbourhood), with each
// superpixel's area, mean HSV, SIFT keypoint count, centroid and bounding box.
//
//   SuperpixelGraph g = BuildSuperpixelGraph(segmentation, cylinder, keypoints, image_size);
//   for (const Adjacency& a : g.neighbors[v]) Use(a.node, a.boundary_length);
//
// Thread-compatible value type.
#pragma once

#include <span>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/segmentation/color.h"
#include "core/segmentation/superpixels.h"

namespace placerec {

struct Superpixel {
  double area = 0.0;       // s_i of eq. (1) and (3): pixels at full image resolution
  Hsv mean_colour;         // mean HSV, hue averaged as an angle
  int sift_count = 0;      // n_i of eq. (1): SIFT keypoints whose location falls inside
  cv::Point2d centroid;    // full-resolution pixel coordinates
  cv::Rect bbox;           // full-resolution bounding box
  bool touches_top = false;     // has a pixel on the image's first row
  bool touches_bottom = false;  // has a pixel on the image's last row
};

struct Adjacency {
  int node = 0;             // the neighbouring superpixel
  int boundary_length = 0;  // 4-neighbour pixel pairs shared, at the segmentation's resolution
};

struct SuperpixelGraph {
  std::vector<Superpixel> nodes;                  // V, indexed by superpixel label
  std::vector<std::vector<Adjacency>> neighbors;  // E, each list sorted by node
  std::vector<int> keypoint_node;                 // superpixel of each SIFT keypoint, by keypoint index
  cv::Size image_size;                            // full resolution

  int size() const { return static_cast<int>(nodes.size()); }
};

// Builds G from a segmentation at its working resolution, the image in
// cylinder coordinates at that same resolution (BgrToCylinder) and the SIFT
// keypoints at full resolution.
SuperpixelGraph BuildSuperpixelGraph(const SuperpixelSegmentation& segmentation,
                                     const cv::Mat& cylinder,
                                     std::span<const cv::KeyPoint> keypoints,
                                     cv::Size image_size);

}  // namespace placerec
