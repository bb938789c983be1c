#include "core/flags/pipeline_flags.h"

namespace placerec::cli {

void PipelineFlags::Register(CLI::App& command) {
  command.add_option("--rw-mode", random_walk_mode,
                     "random-walk graph: superpixel (default) or pixel (the pixel lattice)")
      ->check(CLI::IsMember({"superpixel", "pixel"}));
  command.add_option("--superpixels", superpixel_method,
                     "superpixel method: fh (Felzenszwalb-Huttenlocher, default), fh-opencv "
                     "(OpenCV ximgproc's implementation of it) or slic")
      ->check(CLI::IsMember({"fh", "fh-opencv", "slic"}));
  command.add_option("--working-side", options.working_max_side,
                     "longer side of the working image for superpixels and random walks")
      ->capture_default_str();
  command.add_option("--max-analysis-side", options.max_analysis_side,
                     "the per-frame cost bound: frames with a longer side above this are brought down to it "
                     "before SIFT (large JPEGs are decoded at 1/2..1/8 scale)")
      ->capture_default_str();
  command.add_option("--max-analysis-pixels", options.max_analysis_pixels,
                     "the per-frame cost bound: frames with more pixels than this are brought down to it before SIFT")
      ->capture_default_str();
  command.add_flag("--enlarge-small,!--no-enlarge-small", options.enlarge_small,
                   "enlarge frames smaller than the working side for the segmentation");
  command.add_option("--fh-k", options.superpixels.fh_k, "Felzenszwalb-Huttenlocher scale k")
      ->capture_default_str();
  command.add_option("--fh-min-size", options.superpixels.fh_min_size,
                     "Felzenszwalb-Huttenlocher minimum component size (working pixels)")
      ->capture_default_str();
  command.add_option("--alpha", options.sky_ground.alpha, "alpha of eq. (1)")->capture_default_str();
  command.add_option("--beta", options.saliency.beta, "beta of eq. (3)")->capture_default_str();
  command.add_option("--saliency-threshold", options.saliency.threshold,
                     "eq. (3) threshold for a salient object")
      ->capture_default_str();
  command.add_option("--saliency-selection", saliency_selection,
                     "salient objects: budget (a share of each frame's keypoints, default) or threshold "
                     "(eq. (3) with one threshold for every frame)")
      ->check(CLI::IsMember({"budget", "threshold"}));
  command.add_option("--target-share", options.saliency.target_share,
                     "budget: share of the frame's keypoints the salient objects hold")
      ->capture_default_str();
  command.add_option("--max-share", options.saliency.max_share,
                     "budget: a region that would take the kept share past this is passed over")
      ->capture_default_str();
  command.add_option("--min-objects", options.saliency.min_objects,
                     "budget: fewest salient objects a frame keeps when it has that many")
      ->capture_default_str();
  command.add_flag("--split-pieces,!--no-split-pieces", options.saliency.split_pieces,
                   "budget: a frame with fewer than --min-objects salient objects has its oversized pieces "
                   "split into superpixels and is judged again")
      ->capture_default_str();
  command.add_option("--sift-min-side", options.sift.min_detection_side,
                     "frames whose longer side is below this are enlarged to it for SIFT (0: never)")
      ->capture_default_str();
  command.add_option("--rw-beta", options.random_walk.beta,
                     "random-walk edge weight exp(-beta * D_cyl^2)")
      ->capture_default_str();
}

Status PipelineFlags::Resolve() {
  options.random_walk.mode = random_walk_mode == "pixel" ? RandomWalkGraphMode::kPixelLattice
                                                         : RandomWalkGraphMode::kSuperpixelGraph;
  options.superpixels.method = superpixel_method == "slic"        ? SuperpixelMethod::kSlic
                               : superpixel_method == "fh-opencv" ? SuperpixelMethod::kFelzenszwalbOpenCv
                                                                  : SuperpixelMethod::kFelzenszwalb;
  options.saliency.selection = saliency_selection == "threshold" ? SaliencyOptions::Selection::kThreshold
                                                                 : SaliencyOptions::Selection::kBudget;
  return options.Validate();
}

}  // namespace placerec::cli
