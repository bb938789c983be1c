// Superpixels: the "puzzle pieces" of Section II. Felzenszwalb-Huttenlocher
// graph segmentation (the paper's [22], as in Hoiem et al. [20]) by default,
// SLIC as an alternative, both from OpenCV ximgproc.
//
//   std::unique_ptr<SuperpixelSegmenter> s = MakeSuperpixelSegmenter(options);
//   Result<SuperpixelSegmentation> seg = s->Segment(working_bgr);
//
// Segmenters are thread-compatible: use one per thread.
#pragma once

#include <memory>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace placerec {

enum class SuperpixelMethod {
  kFelzenszwalb,        // graph-based segmentation [22], the paper's choice (core/segmentation/felzenszwalb.h)
  kFelzenszwalbOpenCv,  // the same algorithm as OpenCV ximgproc implements it, for cross-checks
  kSlic,                // simple linear iterative clustering (OpenCV ximgproc), for comparison
};

struct SuperpixelOptions {
  SuperpixelMethod method = SuperpixelMethod::kFelzenszwalb;  // the paper's [22]
  // Felzenszwalb-Huttenlocher: Gaussian smoothing before building the graph
  // (the value of [22]'s own experiments).
  double fh_sigma = 0.5;
  // Felzenszwalb-Huttenlocher scale k: larger k, larger superpixels. Chosen with
  // fh_min_size so a 384x256 working image gives a few hundred superpixels,
  // the granularity of Fig. 1(b).
  float fh_k = 300.0f;
  // Felzenszwalb-Huttenlocher: components smaller than this many working pixels
  // are merged into a neighbour in post-processing.
  int fh_min_size = 50;
  // SLIC: average superpixel side in working pixels.
  int slic_region_size = 16;
  // SLIC: compactness (larger, more regular superpixels).
  float slic_ruler = 10.0f;
  // SLIC: iterations of the clustering.
  int slic_iterations = 10;

  Status Validate() const;
};

// Labels 0..count-1 per pixel at the resolution of the image segmented.
struct SuperpixelSegmentation {
  cv::Mat labels;  // CV_32S, one label per pixel, every label in [0, count) used
  int count = 0;   // number of superpixels
};

class SuperpixelSegmenter {
 public:
  virtual ~SuperpixelSegmenter() = default;
  // Segments an 8-bit BGR image. Internal error if OpenCV fails.
  virtual Result<SuperpixelSegmentation> Segment(const cv::Mat& bgr) = 0;
};

// options must be valid (Validate()).
std::unique_ptr<SuperpixelSegmenter> MakeSuperpixelSegmenter(const SuperpixelOptions& options);

}  // namespace placerec
