// The core pipeline of Sections II and III.A: from an image to a scene
// description (SIFT, superpixels, the superpixel graph, sky and ground, the
// jigsaw-puzzle grouping, salient objects).
//
//   Pipeline pipeline(PipelineOptions{});             // options.Validate() first
//   Result<SceneDescription> scene = pipeline.DescribeEncoded(jpeg_bytes);
//
// Thread-compatible: a Pipeline reuses its buffers, so use one per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include <opencv2/core.hpp>

#include "core/image_decode.h"
#include "core/scene.h"
#include "core/segmentation/jigsaw.h"
#include "core/segmentation/random_walker.h"
#include "core/segmentation/saliency.h"
#include "core/segmentation/sky_ground.h"
#include "core/segmentation/superpixels.h"
#include "core/sift.h"
#include "core/status.h"

namespace placerec {

struct PipelineOptions {
  ImageLimits limits;             // what DescribeEncoded accepts
  SiftOptions sift;               // Lowe's defaults
  // The per-frame cost bound: a frame whose longer side is above
  // max_analysis_side or whose area is above max_analysis_pixels is brought
  // down (INTER_AREA, aspect kept) to the largest size within both right
  // after decoding, before SIFT; a large JPEG is decoded at 1/2..1/8 scale
  // on the way (DecodeImageReduced). SIFT's scale space of a 24 Mpx frame is
  // gigabytes; within the bound it is ~120 MB. The shared photos (768x512,
  // 0.39 Mpx) are within it, so their figures are unchanged; the bound makes
  // a 24 Mpx frame cost ~2-3x a 640x480 one (core/README.md "Per-frame cost
  // bound"). The scene (its size, keypoints, boxes) is of the frame as analysed.
  int max_analysis_side = 1024;
  std::int64_t max_analysis_pixels = 524'288;  // 1024x512
  // Superpixels, the graph and the random walks run on a copy whose longer
  // side is at most this (labels keep full-resolution areas and positions);
  // measured to keep the grouping while cutting segmentation time 4x at
  // 768x512 (see README "Working resolution").
  int working_max_side = 384;
  // A frame whose longer side is below working_max_side is enlarged to it
  // for the segmentation, so that superpixels and objects are the same size
  // relative to the frame at every resolution (the superpixel parameters
  // are in working pixels): the corridor's 160x120 frames made 37
  // superpixels and 1-5 salient objects at their own size.
  bool enlarge_small = true;
  SuperpixelOptions superpixels;  // Felzenszwalb-Huttenlocher [22] by default
  SkyGroundOptions sky_ground;    // eq. (1) and (2)
  RandomWalkOptions random_walk;  // Grady [13], superpixel graph mode by default
  JigsawOptions jigsaw;           // Section II.B
  SaliencyOptions saliency;       // eq. (3)

  Status Validate() const;
};

class Pipeline {
 public:
  // options must be valid.
  explicit Pipeline(const PipelineOptions& options);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Decodes (bounded by options.limits) and describes. InvalidArgument for
  // bad bytes; Internal if a library fails. When `decoded` is given it
  // receives the BGR image as analysed (within the analysis bound).
  Result<SceneDescription> DescribeEncoded(std::span<const std::uint8_t> bytes,
                                           cv::Mat* decoded = nullptr);

  // Describes an 8-bit BGR image of at least limits.min_side per side,
  // brought down to the analysis bound first when it is larger.
  Result<SceneDescription> Describe(const cv::Mat& bgr);

  const PipelineOptions& options() const { return options_; }

 private:
  // `bgr` brought down to the analysis bound (INTER_AREA), or itself.
  Result<cv::Mat> BringDown(const cv::Mat& bgr) const;
  Result<SceneDescription> DescribeAnalysed(const cv::Mat& bgr);

  PipelineOptions options_;
  SiftExtractor sift_;
  std::unique_ptr<SuperpixelSegmenter> segmenter_;
  cv::Mat working_;  // reused working-resolution copy
};

}  // namespace placerec
