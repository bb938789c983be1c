// Salient objects, Section III.A: regions "not too big" and "highly
// distinctive", by eq. (3): saliency(v_i) = exp(-beta * s_i / n_i).
//
//   std::vector<Region> regions = MeasureRegions(graph, grouping, options);
//
// Thread-safe (pure functions).
#pragma once

#include <vector>

#include "core/scene.h"
#include "core/segmentation/jigsaw.h"
#include "core/segmentation/superpixel_graph.h"
#include "core/status.h"

namespace placerec {

struct SaliencyOptions {
  // beta of eq. (3), per (full-resolution pixels per keypoint). With the
  // threshold below an object is salient under -ln(threshold)/beta = 116
  // pixels per keypoint. Chosen by measurement so about 30% of SIFT
  // descriptors are kept on the Strecha photos, as in Table 1 (0.005 keeps
  // 48%, 0.006 34%, 0.007 23%, 0.01 9%; core/README.md). Used by
  // Selection::kThreshold; the budget ranks by eq. (3) whatever beta is.
  double beta = 0.006;
  // "Any region that has saliency value higher than a threshold value will be
  // selected as a salient object" (Selection::kThreshold).
  double threshold = 0.5;
  // How a frame's salient objects are chosen from the regions eq. (3) ranks.
  //  kThreshold: the sentence above with one beta for every frame, an
  //    absolute keypoint-density threshold (116 pixels a keypoint): on photos
  //    less textured than the Strecha facades it leaves frames with no
  //    salient object, on more textured ones it keeps nearly every descriptor.
  //  kBudget (default): the threshold is the frame's own. Regions are taken
  //    in descending eq. (3) saliency until they hold target_share of the
  //    frame's keypoints ("only 30% of detected SIFT descriptors were
  //    recorded", Table 1), and at least min_objects of them.
  enum class Selection { kThreshold, kBudget } selection = Selection::kBudget;
  // The share of the frame's keypoints the budget fills (Table 1's 30%).
  double target_share = 0.25;
  // A region that would take the kept share past this is passed over (one
  // textured region must not take the frame's whole budget and more).
  double max_share = 0.45;
  // Fewest salient objects a frame keeps when it has that many candidate
  // regions, even past target_share: a place needs several landmarks.
  int min_objects = 3;
  // "Only keep those salient objects with a certain number of affine
  // covariant features inside as landmarks" (Section I): fewer than this many
  // keypoints cannot be matched reliably.
  int min_sift = 8;
  // Criterion 1, "the objects should not be too big": a region over this
  // fraction of the image is likely occluded from another view point.
  double max_area_fraction = 0.25;
  // Criterion 1 in keypoints: an object region holding more than this share
  // of the frame's keypoints is split into its pieces as well, and the
  // budget takes no region that still holds more, so that no single object
  // carries the place alone (on the corridor's frames one textured wall
  // held 43% and left room for no second object).
  double max_keypoint_share = 0.2;
  // A region over max_area_fraction (or max_keypoint_share) is a surface (a
  // wall of one colour with the objects on it), not an object: split it back
  // into its pieces (each large superpixel with the small ones given to it)
  // and judge those.
  bool split_oversized = true;
  // When the budget then finds fewer than min_objects salient objects, a
  // piece still over either bound (one large superpixel with its small
  // ones: one textured wall of a corridor frame held 38% of its keypoints)
  // is split into its superpixels, the finest parts the segmentation knows,
  // and the frame judged again. Only then: on the Strecha photos, which
  // have objects enough, splitting every such piece cut castle-P30's recall
  // at 100% precision from 0.93 to 0.71 (core/README.md).
  bool split_pieces = true;

  Status Validate() const;
};

// Eq. (3); 0 when the region holds no keypoint.
double Saliency(double area, int sift_count, double beta);

// One Region per grouping region with area, SIFT count, bbox and saliency;
// `salient` set by eq. (3), min_sift and max_area_fraction. With
// split_oversized, oversized object regions are first split into their
// pieces (and, with split_pieces, into superpixels when too few objects
// result), which rewrites grouping.region_of and grouping.region_kind.
std::vector<Region> MeasureRegions(const SuperpixelGraph& graph, Grouping& grouping,
                                   const SaliencyOptions& options);

}  // namespace placerec
