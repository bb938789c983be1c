#include "core/scene.h"

#include <cmath>
#include <string>

namespace placerec {
namespace {

constexpr int kSiftDescriptorLength = 128;

Status Invalid(const std::string& what) { return InvalidArgumentError("scene description: " + what); }

bool Finite(double value) { return std::isfinite(value); }

bool Inside(const cv::Rect& box, cv::Size size) {
  return box.x >= 0 && box.y >= 0 && box.width >= 0 && box.height >= 0 && box.x <= size.width - box.width &&
         box.y <= size.height - box.height;
}

// SIFT's keypoints lie inside the image; half a pixel of slack for the
// sub-pixel refinement at the border.
bool Inside(const cv::Point2f& p, cv::Size size) {
  return Finite(p.x) && Finite(p.y) && p.x >= -0.5f && p.y >= -0.5f && p.x <= size.width + 0.5f &&
         p.y <= size.height + 0.5f;
}

Status ValidateFrame(const SceneDescription& scene, int max_side, std::int64_t max_pixels) {
  const cv::Size size = scene.image_size;
  if (size.width < 1 || size.height < 1 || size.width > max_side || size.height > max_side ||
      static_cast<std::int64_t>(size.width) * size.height > max_pixels) {
    return Invalid("frame size " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                   " is outside 1.." + std::to_string(max_side) + " a side and " + std::to_string(max_pixels) +
                   " pixels");
  }
  return Status::Ok();
}

Status ValidateKeypoints(const SceneDescription& scene) {
  const std::size_t n = scene.keypoints.size();
  const cv::Mat& d = scene.descriptors;
  if (d.type() != CV_32F || d.cols != kSiftDescriptorLength || static_cast<std::size_t>(d.rows) != n) {
    return Invalid(std::to_string(n) + " keypoints need as many CV_32F descriptor rows of 128 values");
  }
  if (n > 0 && !cv::checkRange(d, true, nullptr, 0.0, 256.0)) return Invalid("a descriptor value is outside [0, 255]");
  if (scene.sift_total != static_cast<int>(n)) return Invalid("sift_total is not the keypoint count");
  if (scene.object_of_keypoint.size() != n) return Invalid("object_of_keypoint needs one entry per keypoint");
  const int objects = static_cast<int>(scene.salient_objects.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (!Inside(scene.keypoints[k].pt, scene.image_size)) {
      return Invalid("keypoint " + std::to_string(k) + " is not inside the frame");
    }
    const int o = scene.object_of_keypoint[k];
    if (o < -1 || o >= objects) return Invalid("keypoint " + std::to_string(k) + " names object " + std::to_string(o));
  }
  return Status::Ok();
}

Status ValidateRegions(const SceneDescription& scene) {
  if (scene.superpixel_count < static_cast<int>(scene.regions.size())) {
    return Invalid("more regions than superpixels");
  }
  for (std::size_t r = 0; r < scene.regions.size(); ++r) {
    const Region& region = scene.regions[r];
    if (!Finite(region.area) || region.area < 0.0 || !Finite(region.saliency) || region.saliency < 0.0 ||
        region.sift_count < 0 || region.sift_count > scene.sift_total || !Inside(region.bbox, scene.image_size)) {
      return Invalid("region " + std::to_string(r) + " has a negative, non-finite or out-of-frame figure");
    }
  }
  return Status::Ok();
}

// Each object's keypoints and descriptors are the frame's marked with its index, in order.
Status ValidateObjectKeypoints(const SceneDescription& scene, std::size_t o) {
  const SalientObject& object = scene.salient_objects[o];
  std::size_t next = 0;
  for (std::size_t k = 0; k < scene.keypoints.size(); ++k) {
    if (scene.object_of_keypoint[k] != static_cast<int>(o)) continue;
    if (next >= object.keypoints.size() || object.keypoints[next].pt != scene.keypoints[k].pt ||
        cv::norm(object.descriptors.row(static_cast<int>(next)), scene.descriptors.row(static_cast<int>(k)),
                 cv::NORM_INF) != 0.0) {
      return Invalid("object " + std::to_string(o) + "'s keypoints are not the frame's marked with it");
    }
    ++next;
  }
  if (next != object.keypoints.size()) return Invalid("object " + std::to_string(o) + " holds other keypoints");
  return Status::Ok();
}

Status ValidateObjects(const SceneDescription& scene) {
  std::vector<bool> region_taken(scene.regions.size(), false);
  int kept = 0;
  for (std::size_t o = 0; o < scene.salient_objects.size(); ++o) {
    const SalientObject& object = scene.salient_objects[o];
    const std::string which = "object " + std::to_string(o);
    if (object.region < 0 || object.region >= static_cast<int>(scene.regions.size()) ||
        !scene.regions[static_cast<std::size_t>(object.region)].salient ||
        region_taken[static_cast<std::size_t>(object.region)]) {
      return Invalid(which + " is not of a distinct salient region");
    }
    region_taken[static_cast<std::size_t>(object.region)] = true;
    if (!Finite(object.area) || object.area < 0.0 || !Finite(object.saliency) || object.saliency < 0.0 ||
        !Inside(object.bbox, scene.image_size)) {
      return Invalid(which + " has a negative, non-finite or out-of-frame figure");
    }
    if (object.descriptors.type() != CV_32F || object.descriptors.cols != kSiftDescriptorLength ||
        static_cast<std::size_t>(object.descriptors.rows) != object.keypoints.size()) {
      return Invalid(which + " needs one CV_32F descriptor row of 128 values per keypoint");
    }
    if (Status s = ValidateObjectKeypoints(scene, o); !s.ok()) return s;
    kept += static_cast<int>(object.keypoints.size());
  }
  if (scene.sift_kept != kept) return Invalid("sift_kept is not the salient objects' keypoint count");
  return Status::Ok();
}

}  // namespace

Status ValidateSceneDescription(const SceneDescription& scene, int max_side, std::int64_t max_pixels) {
  if (Status s = ValidateFrame(scene, max_side, max_pixels); !s.ok()) return s;
  if (Status s = ValidateKeypoints(scene); !s.ok()) return s;
  if (Status s = ValidateRegions(scene); !s.ok()) return s;
  return ValidateObjects(scene);
}

}  // namespace placerec
