// Draws a scene description over its image, like Fig. 1(a) of the paper:
// region boundaries, sky and ground tinted, each salient object outlined in
// its own colour with its SIFT keypoints.
#pragma once

#include <opencv2/core.hpp>

#include "core/scene.h"

namespace placerec::cli {

// A distinct colour for the i-th object (golden-angle hues).
cv::Scalar ObjectColour(int index);

// bgr: the full-resolution image the scene was described from.
cv::Mat DrawSceneOverlay(const cv::Mat& bgr, const SceneDescription& scene);

}  // namespace placerec::cli
