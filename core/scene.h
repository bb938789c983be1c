// The scene description: everything the pipeline learned from one image,
// as one value. The place database and the storage mirror consume it.
// Thread-compatible value type.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/status.h"

namespace placerec {

// What a region of the final segmentation is (Section II).
enum class RegionKind : std::uint8_t { kSky, kGround, kObject };

// What the jigsaw testing loop (Section II.B) decided, for measuring and for comparing graph modes.
struct JigsawStats {
  int known_at_start = 0;      // |V_k| after sky and ground
  int large = 0;               // |V_uk,b|
  int small = 0;               // |V_uk,s|
  int tests = 0;               // random-walk solves run
  int decided_directly = 0;    // large superpixels put straight into V_k
  int undecided = 0;           // large superpixels that went through V_ud
  int merged_pairs = 0;        // undecided pairs that both agreed
  int small_assigned = 0;      // small superpixels given to a large neighbour
  int small_independent = 0;   // small superpixels left as small objects
};

// One region of the final segmentation: the sky, the ground, or an object
// (one or more superpixels grouped by the jigsaw puzzle).
struct Region {
  RegionKind kind = RegionKind::kObject;
  std::vector<int> superpixels;  // members, ascending
  double area = 0.0;             // s_i of eq. (3), full-resolution pixels
  int sift_count = 0;            // n_i of eq. (3)
  cv::Rect bbox;                 // full resolution
  double saliency = 0.0;         // eq. (3); 0 for sky and ground
  bool salient = false;          // selected as a salient object
};

// A salient object (Section III.A): a landmark of the place.
struct SalientObject {
  int region = 0;                               // index into SceneDescription::regions
  cv::Rect bbox;                                // full resolution
  double area = 0.0;                            // full-resolution pixels
  double saliency = 0.0;                        // eq. (3)
  std::vector<std::vector<cv::Point>> contour;  // outer contours, full-resolution pixels
  std::vector<cv::KeyPoint> keypoints;          // the SIFT keypoints inside
  cv::Mat descriptors;                          // CV_32F, one row per keypoint
};

// Milliseconds per stage of one Describe() call.
struct StageTimings {
  double decode_ms = 0.0;       // header checks and JPEG/PNG decoding (0 when given pixels)
  double resize_ms = 0.0;       // working-resolution copy and HSV conversion
  double sift_ms = 0.0;         // SIFT detection and description
  double superpixels_ms = 0.0;  // superpixel segmentation
  double graph_ms = 0.0;        // superpixel graph G = (V, E)
  double sky_ground_ms = 0.0;   // eq. (1), eq. (2) growth
  double jigsaw_ms = 0.0;       // random-walk testing loop and grouping
  double saliency_ms = 0.0;     // eq. (3) and object extraction
  double total_ms = 0.0;        // the whole Describe() call
};

struct SceneDescription {
  cv::Size image_size;               // full resolution
  int sift_total = 0;                // keypoints detected in the image
  int sift_kept = 0;                 // keypoints inside salient objects (what a database stores)
  // Every keypoint and descriptor of the frame (step 1). Only the salient
  // objects' are ever stored; the place database matches the stored scenes
  // against all of these when it decides this frame (core/frame_matcher.h).
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;               // CV_32F, one row per keypoint
  std::vector<int> object_of_keypoint;  // per keypoint: index into salient_objects, or -1
  int superpixel_count = 0;          // |V|
  cv::Mat superpixel_labels;         // CV_32S, at the working resolution
  std::vector<int> region_of;        // per superpixel: index into regions
  std::vector<Region> regions;       // sky, ground and objects
  std::vector<SalientObject> salient_objects;
  JigsawStats jigsaw;                // what the testing loop decided
  StageTimings timings;
};

// Checks what a place database relies on in a description that came from
// outside this process (an extractor's answer, server/README.md "Two
// tiers"): the frame within max_side and max_pixels; as many descriptor rows
// (CV_32F, 128 columns, values in [0, 255]) and object_of_keypoint entries
// as keypoints, each keypoint finite and inside the frame; regions and
// salient objects with finite non-negative figures and boxes inside the
// frame, each object of a distinct salient region, holding exactly the
// frame's keypoints marked with its index; sift_total and sift_kept their
// counts. InvalidArgument naming the first violation. The segmentation's
// label maps are not checked (the index does not read them).
Status ValidateSceneDescription(const SceneDescription& scene, int max_side, std::int64_t max_pixels);

}  // namespace placerec
