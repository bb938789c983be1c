#include "clients/overlay.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace placerec::cli {
namespace {

// Region index per working-resolution pixel.
cv::Mat RegionImage(const SceneDescription& scene) {
  cv::Mat regions(scene.superpixel_labels.size(), CV_32S);
  for (int y = 0; y < regions.rows; ++y) {
    const int* in = scene.superpixel_labels.ptr<int>(y);
    int* out = regions.ptr<int>(y);
    for (int x = 0; x < regions.cols; ++x) out[x] = scene.region_of[static_cast<std::size_t>(in[x])];
  }
  cv::Mat full;
  cv::resize(regions, full, scene.image_size, 0, 0, cv::INTER_NEAREST);
  return full;
}

void TintBackground(cv::Mat& canvas, const cv::Mat& regions, const SceneDescription& scene) {
  const cv::Vec3b sky(255, 160, 40);     // blue
  const cv::Vec3b ground(40, 140, 200);  // ochre
  for (int y = 0; y < canvas.rows; ++y) {
    const int* r = regions.ptr<int>(y);
    cv::Vec3b* p = canvas.ptr<cv::Vec3b>(y);
    for (int x = 0; x < canvas.cols; ++x) {
      const RegionKind kind = scene.regions[static_cast<std::size_t>(r[x])].kind;
      if (kind == RegionKind::kObject) continue;
      const cv::Vec3b& tint = kind == RegionKind::kSky ? sky : ground;
      for (int c = 0; c < 3; ++c) p[x][c] = static_cast<std::uint8_t>((p[x][c] + tint[c]) / 2);
    }
  }
}

void DrawBoundaries(cv::Mat& canvas, const cv::Mat& regions) {
  for (int y = 0; y + 1 < canvas.rows; ++y) {
    const int* r = regions.ptr<int>(y);
    const int* below = regions.ptr<int>(y + 1);
    cv::Vec3b* p = canvas.ptr<cv::Vec3b>(y);
    for (int x = 0; x + 1 < canvas.cols; ++x) {
      if (r[x] != r[x + 1] || r[x] != below[x]) p[x] = cv::Vec3b(255, 255, 255);
    }
  }
}

}  // namespace

cv::Scalar ObjectColour(int index) {
  const double hue = std::fmod(index * 137.508, 360.0) / 2.0;  // OpenCV 8-bit hue is [0, 180)
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 230, 255));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

cv::Mat DrawSceneOverlay(const cv::Mat& bgr, const SceneDescription& scene) {
  cv::Mat canvas = bgr.clone();
  const cv::Mat regions = RegionImage(scene);
  TintBackground(canvas, regions, scene);
  DrawBoundaries(canvas, regions);
  for (std::size_t i = 0; i < scene.salient_objects.size(); ++i) {
    const SalientObject& object = scene.salient_objects[i];
    const cv::Scalar colour = ObjectColour(static_cast<int>(i));
    cv::drawContours(canvas, object.contour, -1, colour, 2, cv::LINE_AA);
    for (const cv::KeyPoint& kp : object.keypoints) {
      cv::circle(canvas, kp.pt, 2, colour, 1, cv::LINE_AA);
    }
  }
  return canvas;
}

}  // namespace placerec::cli
