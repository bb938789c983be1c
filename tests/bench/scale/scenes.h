// The scenes of placerec-bench-scale: the 66 Strecha photos described once
// (salient objects for ours, every SIFT descriptor for the baseline), and the
// query sets asked of both databases at every size.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/scene.h"
#include "core/segmentation/pipeline.h"
#include "core/sift.h"
#include "core/status.h"
#include "tests/bench/scale/scale_bench.h"

namespace placerec::bench::scale {

struct Photo {
  std::string name;
  SceneDescription description;  // salient objects only are used
  cv::Mat full;                  // every SIFT descriptor of the photo, CV_32F
};

// The photos of castle-P30, Herz-Jesus-P25 and fountain-P11 under
// data/strecha-768, in that order, each sorted by name. The error's message
// names the set or photo that failed.
Result<std::vector<Photo>> DescribeStrechaPhotos(const std::string& data, Pipeline& pipeline, SiftExtractor& sift);

// The query sets, the same at every size and for both databases.
struct QuerySet {
  std::vector<int> matched_photo;                 // which photo each matched query perturbs
  std::vector<SceneDescription> matched;          // fresh perturbations
  std::vector<cv::Mat> matched_full;              // the same photos' full descriptors, fresh noise (CV_8U)
  std::vector<SceneDescription> corridor;         // another place
  std::vector<cv::Mat> corridor_full;
  std::vector<SceneDescription> shuffled;         // matches nothing, same shape as matched
  std::vector<cv::Mat> shuffled_full;
};

// args.queries of each kind: matched queries spread over the photos (fresh
// noise), the same shapes with their descriptors shuffled, and photos of
// data/corridor/query.
Result<QuerySet> MakeQueries(const BenchArgs& args, const std::vector<Photo>& photos, Pipeline& pipeline,
                             SiftExtractor& sift);

}  // namespace placerec::bench::scale
