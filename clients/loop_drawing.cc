#include "clients/loop_drawing.h"

#include <cstdint>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "clients/overlay.h"

namespace placerec::cli {
namespace {

const cv::Scalar kUnmatchedGrey(160, 160, 160);

// Maps full-resolution boxes onto one thumbnail placed at `origin`.
struct Placement {
  cv::Point origin;
  double scale_x = 1.0;
  double scale_y = 1.0;

  cv::Rect Box(const placerec::v1::Box& box) const {
    const int x = origin.x + static_cast<int>(box.x() * scale_x);
    const int y = origin.y + static_cast<int>(box.y() * scale_y);
    return {x, y, std::max(1, static_cast<int>(box.width() * scale_x)),
            std::max(1, static_cast<int>(box.height() * scale_y))};
  }
};

Placement PlaceAt(const SceneThumbnail& thumbnail, cv::Point origin) {
  const placerec::v1::GetSceneResponse& scene = thumbnail.scene;
  Placement placement{origin};
  if (scene.width() > 0) placement.scale_x = static_cast<double>(thumbnail.image.cols) / scene.width();
  if (scene.height() > 0) placement.scale_y = static_cast<double>(thumbnail.image.rows) / scene.height();
  return placement;
}

std::map<int, const placerec::v1::SceneObject*> ObjectsByIndex(const placerec::v1::GetSceneResponse& scene) {
  std::map<int, const placerec::v1::SceneObject*> objects;
  for (const placerec::v1::SceneObject& object : scene.objects()) objects[object.index()] = &object;
  return objects;
}

void Label(cv::Mat& canvas, const placerec::v1::GetSceneResponse& scene, cv::Point origin) {
  const std::string text = "scene " + std::to_string(scene.scene_id());
  const cv::Point at = origin + cv::Point(6, 18);
  cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace

Result<cv::Mat> DecodeThumbnail(const std::string& jpeg) {
  if (jpeg.empty()) return InvalidArgumentError("no thumbnail is stored");
  // Debian's imgcodecs picks a decoder from the first bytes: only JPEG is expected.
  if (jpeg.size() < 3 || static_cast<unsigned char>(jpeg[0]) != 0xFF ||
      static_cast<unsigned char>(jpeg[1]) != 0xD8 || static_cast<unsigned char>(jpeg[2]) != 0xFF) {
    return InvalidArgumentError("the thumbnail is not a JPEG");
  }
  try {
    const std::vector<std::uint8_t> bytes(jpeg.begin(), jpeg.end());
    cv::Mat image = cv::imdecode(bytes, cv::IMREAD_COLOR);
    if (image.empty()) return InvalidArgumentError("the thumbnail does not decode");
    return image;
  } catch (const cv::Exception& e) {
    return InvalidArgumentError(std::string("the thumbnail does not decode: ") + e.what());
  }
}

cv::Mat DrawLoop(const SceneThumbnail& left, const SceneThumbnail& right, const ObjectPairs& pairs) {
  const int width = left.image.cols + right.image.cols;
  const int height = std::max(left.image.rows, right.image.rows);
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  left.image.copyTo(canvas(cv::Rect(0, 0, left.image.cols, left.image.rows)));
  right.image.copyTo(canvas(cv::Rect(left.image.cols, 0, right.image.cols, right.image.rows)));
  const Placement left_place = PlaceAt(left, {0, 0});
  const Placement right_place = PlaceAt(right, {left.image.cols, 0});

  for (const placerec::v1::SceneObject& object : left.scene.objects()) {
    cv::rectangle(canvas, left_place.Box(object.box()), kUnmatchedGrey, 1, cv::LINE_AA);
  }
  for (const placerec::v1::SceneObject& object : right.scene.objects()) {
    cv::rectangle(canvas, right_place.Box(object.box()), kUnmatchedGrey, 1, cv::LINE_AA);
  }
  const auto left_objects = ObjectsByIndex(left.scene);
  const auto right_objects = ObjectsByIndex(right.scene);
  int colour_index = 0;
  for (const auto& [left_index, right_index] : pairs) {
    const auto a = left_objects.find(left_index);
    const auto b = right_objects.find(right_index);
    if (a == left_objects.end() || b == right_objects.end()) continue;
    const cv::Scalar colour = ObjectColour(colour_index++);
    const cv::Rect box_a = left_place.Box(a->second->box());
    const cv::Rect box_b = right_place.Box(b->second->box());
    cv::rectangle(canvas, box_a, colour, 2, cv::LINE_AA);
    cv::rectangle(canvas, box_b, colour, 2, cv::LINE_AA);
    cv::line(canvas, (box_a.tl() + box_a.br()) / 2, (box_b.tl() + box_b.br()) / 2, colour, 2, cv::LINE_AA);
  }
  Label(canvas, left.scene, {0, 0});
  Label(canvas, right.scene, {left.image.cols, 0});
  return canvas;
}

}  // namespace placerec::cli
