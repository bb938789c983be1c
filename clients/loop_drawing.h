// Draws a loop like Fig. 4 and 5 of the paper: the two scenes' thumbnails
// side by side, each matched object pair outlined in the same colour and
// joined by a line, the unmatched objects outlined thinly in grey.
//
//   Result<cv::Mat> left = DecodeThumbnail(scene_a.thumbnail_jpeg());
//   cv::Mat picture = DrawLoop({*left, scene_a}, {*right, scene_b}, pairs);
//
// Object boxes are in full-resolution coordinates (GetSceneResponse width x
// height) and are scaled to the thumbnails. Thread-safe (pure functions).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "placerec/v1/placerec.pb.h"

namespace placerec::cli {

struct SceneThumbnail {
  cv::Mat image;                                // BGR, the decoded thumbnail
  const placerec::v1::GetSceneResponse& scene;  // its metadata and objects
};

// (object index in the left scene, object index in the right scene)
using ObjectPairs = std::vector<std::pair<int, int>>;

// The stored JPEG thumbnail as BGR; InvalidArgument when it is empty, not a
// JPEG or does not decode.
Result<cv::Mat> DecodeThumbnail(const std::string& jpeg);

// The picture: left.image.cols + right.image.cols wide, the taller
// thumbnail's height high. Pairs naming objects a scene lacks are skipped.
cv::Mat DrawLoop(const SceneThumbnail& left, const SceneThumbnail& right, const ObjectPairs& pairs);

}  // namespace placerec::cli
