// Sky and ground (ceiling and floor indoors), the "outside edges" of the
// jigsaw puzzle that Section II.B assembles first.
//
//   SkyGround sg = DetectSkyGround(graph, options);
//   if (sg.kind[v] == BackgroundKind::kSky) ...
//
// "First the uniform superpixels located in the top and bottom portion of the
// image are selected" by eq. (1); "if v_i is selected to being part of the sky
// or ground plane, then all its similar neighboring superpixels are also
// selected", similarity being the cylindrical HSV distance of eq. (2).
// Thread-safe (pure functions).
#pragma once

#include <vector>

#include "core/segmentation/superpixel_graph.h"
#include "core/status.h"

namespace placerec {

struct SkyGroundOptions {
  // alpha of eq. (1), per full-resolution pixel. With the paper's threshold
  // 0.98, a superpixel is uniform below -ln(0.98)/alpha keypoints per pixel:
  // 40 puts that at 5.1e-4, one tenth of the mean SIFT density of the Strecha
  // photos (4.9e-3), below the mode of the textured top and bottom
  // superpixels (1e-3 to 1e-2; README "Parameters").
  double alpha = 40.0;
  // Eq. (1) threshold: "in our work, we choose the threshold = 0.98".
  double uniform_threshold = 0.98;
  // "Top portion": a superpixel whose centroid lies in this top fraction of
  // the image height may seed the sky (ceiling).
  double top_fraction = 1.0 / 3.0;
  // "Bottom portion": likewise for the ground (floor) from the bottom.
  double bottom_fraction = 1.0 / 3.0;
  // Smallest seed, as a fraction of the image area. Eq. (1) can only tell a
  // uniform patch from a textured one when the patch is large enough to show
  // keypoints: on 1% of a 768x512 photo the mean density of the Strecha
  // photos predicts ~20 keypoints, while a sliver along an object's edge
  // holds none whatever its texture.
  double min_seed_area_fraction = 0.01;
  // Neighbours closer than this by eq. (2) are "similar" and join the sky or
  // ground (D_cyl in [0, sqrt(5)]; chosen by measurement, see README).
  double similar_distance = 0.08;

  Status Validate() const;
};

enum class BackgroundKind : std::uint8_t {
  kNone = 0,    // not sky or ground: V_uk
  kSky = 1,     // reached from a uniform seed in the top portion
  kGround = 2,  // reached from a uniform seed in the bottom portion
};

struct SkyGround {
  std::vector<BackgroundKind> kind;  // per superpixel
  int sky_count = 0;                 // superpixels labelled sky
  int ground_count = 0;              // superpixels labelled ground
};

// Eq. (1): uniform(v_i) = exp(-alpha * n_i / s_i).
double Uniformity(int sift_count, double area, double alpha);

SkyGround DetectSkyGround(const SuperpixelGraph& graph, const SkyGroundOptions& options);

}  // namespace placerec
