// Felzenszwalb-Huttenlocher graph-based segmentation [22] (IJCV 2004), the
// superpixels of the paper (via Hoiem et al. [20]).
//
//   cv::Mat labels;
//   int count = FelzenszwalbSegment(bgr, FelzenszwalbParams{}, labels);
//
// The same algorithm as OpenCV ximgproc's GraphSegmentation (4-connected
// pixel graph, Euclidean colour distance after Gaussian smoothing, edges in
// increasing weight, merge while w <= min(Int(C1) + k/|C1|, Int(C2) + k/|C2|),
// then merge components under min_size), with the edge sort done by a
// counting sort on weights quantised to 1/64 of a grey level instead of a
// comparison sort: at 384x256 that takes the segmentation from ~50 ms to
// ~12 ms, which the pipeline's time budget needs (README "Superpixels").
// Thread-safe (pure function).
#pragma once

#include <opencv2/core.hpp>

namespace placerec {

struct FelzenszwalbParams {
  double sigma = 0.5;  // Gaussian smoothing before building the graph
  float k = 300.0f;    // scale: larger k, larger components
  int min_size = 50;   // components smaller than this (pixels) are merged away
  // 8-connected graph as in [22]'s own code; 4-connected (default) as in
  // OpenCV ximgproc, whose labels ours then match (Rand index 0.99 on the
  // Strecha photos, tests/core/segmentation/superpixels_test.cc).
  bool eight_connected = false;
};

// Segments an 8-bit BGR image; fills `labels` (CV_32S, 0..count-1, every
// label used, numbered in raster order of first appearance) and returns count.
int FelzenszwalbSegment(const cv::Mat& bgr, const FelzenszwalbParams& params, cv::Mat& labels);

}  // namespace placerec
