#include "storage/frame_validation.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "storage/blob_codec.h"
#include "storage/schema.h"

namespace placerec::storage {

std::string KeyText(const ObjectKey& key) {
  std::string text = "(";
  text += std::to_string(key.scene.value);
  text += ", ";
  text += std::to_string(key.index);
  text += ")";
  return text;
}

Status InvalidFrame(const StoredScene& scene, const std::string& what) {
  return InvalidArgumentError("frame of scene " + std::to_string(scene.id.value) + ": " + what);
}

namespace {

Status ValidateScene(const StoredScene& scene) {
  if (scene.id.value < 1 || scene.id.value >= kMaxSceneId) {
    return InvalidFrame(scene, "scene id must be in [1, 2^46)");
  }
  if (scene.robot.value.empty()) return InvalidFrame(scene, "robot id is empty");
  if (!std::isfinite(scene.capture_time)) return InvalidFrame(scene, "capture time is not finite");
  if (scene.image_size.width < 0 || scene.image_size.height < 0) return InvalidFrame(scene, "negative image size");
  if (scene.sift_total < 0) return InvalidFrame(scene, "negative sift_total");
  if (scene.objects.size() >= static_cast<std::size_t>(kObjectsPerScene)) {
    return InvalidFrame(scene, "more than 65535 objects");
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const StoredObject& o = scene.objects[i];
    const std::string which = "object " + std::to_string(i) + ": ";
    if (!o.descriptors.empty() && (o.descriptors.type() != CV_8U || o.descriptors.cols != kDescriptorBytes ||
                                   o.descriptors.dims != 2)) {
      return InvalidFrame(scene, which + "descriptors must be CV_8U with 128 columns");
    }
    if (o.keypoints.size() != static_cast<std::size_t>(o.descriptors.rows)) {
      return InvalidFrame(scene, which + std::to_string(o.keypoints.size()) + " keypoints for " +
                                std::to_string(o.descriptors.rows) + " descriptor rows");
    }
    if (o.bbox.width < 0 || o.bbox.height < 0) return InvalidFrame(scene, which + "negative bounding box size");
    if (!std::isfinite(o.area) || !std::isfinite(o.saliency)) {
      return InvalidFrame(scene, which + "area and saliency must be finite");
    }
  }
  return Status::Ok();
}

// A landmark is an object of this scene or of an earlier one.
Status ValidateLandmarkId(const StoredScene& scene, const LandmarkId& landmark) {
  const bool here = landmark.scene == scene.id;
  if (landmark.index < 0 || landmark.scene.value < 1 || landmark.scene > scene.id ||
      (here && landmark.index >= static_cast<int>(scene.objects.size()))) {
    return InvalidFrame(scene, "landmark " + KeyText(landmark) + " is not an object of this or an earlier scene");
  }
  return Status::Ok();
}

Result<FrameLandmarks> ValidateLandmarks(const Decision& decision) {
  const StoredScene& scene = decision.scene;
  if (decision.index_object.size() != scene.objects.size()) {
    return InvalidFrame(scene, std::to_string(decision.index_object.size()) + " index_object flags for " +
                              std::to_string(scene.objects.size()) + " objects");
  }
  std::set<ObjectKey> promoted;
  for (const ObjectKey& key : decision.promoted) {
    if (key.scene >= scene.id || key.scene.value < 1 || key.index < 0 || key.index >= kObjectsPerScene) {
      return InvalidFrame(scene, "promoted object " + KeyText(key) + " is not an object of an earlier scene");
    }
    if (!promoted.insert(key).second) return InvalidFrame(scene, "object " + KeyText(key) + " is promoted twice");
  }
  FrameLandmarks landmarks;
  landmarks.of_object.resize(scene.objects.size());
  for (const auto& [object, landmark] : decision.landmark_of) {
    if (Status s = ValidateLandmarkId(scene, landmark); !s.ok()) return s;
    if (object.scene == scene.id) {
      const std::size_t i = static_cast<std::size_t>(object.index);
      if (object.index < 0 || i >= scene.objects.size() || !decision.index_object[i]) {
        return InvalidFrame(scene, "landmark_of names " + KeyText(object) + ", not an index object of this scene");
      }
      if (landmarks.of_object[i]) return InvalidFrame(scene, "object " + KeyText(object) + " has two landmarks");
      landmarks.of_object[i] = landmark;
      continue;
    }
    const std::size_t next = landmarks.of_promoted.size();
    if (next >= decision.promoted.size() || decision.promoted[next] != object) {
      return InvalidFrame(scene, "landmark_of entry " + KeyText(object) +
                                " is neither an object of this scene nor the next promoted object");
    }
    landmarks.of_promoted.push_back(landmark);
  }
  if (landmarks.of_promoted.size() != decision.promoted.size()) {
    return InvalidFrame(scene, "a promoted object has no landmark");
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    if (decision.index_object[i] && !landmarks.of_object[i]) {
      return InvalidFrame(scene, "index object " + std::to_string(i) + " has no landmark");
    }
  }
  return landmarks;
}

Status ValidateLoops(const Decision& decision) {
  const StoredScene& scene = decision.scene;
  std::set<SceneId> seen;
  for (const Loop& loop : decision.loops) {
    const std::string which = "loop to scene " + std::to_string(loop.scene.value) + ": ";
    if (loop.scene >= scene.id || loop.scene.value < 1) return InvalidFrame(scene, which + "not an earlier scene");
    if (!seen.insert(loop.scene).second) return InvalidFrame(scene, which + "listed twice");
    if (!(loop.score >= 0.0 && loop.score <= 1.0)) return InvalidFrame(scene, which + "score must be in [0, 1]");
    if (loop.inliers < -1) return InvalidFrame(scene, which + "inliers must be >= -1");
    for (const ObjectPair& pair : loop.pairs) {
      if (pair.query < 0 || pair.query >= static_cast<int>(scene.objects.size()) || pair.other < 0 ||
          pair.correspondences < 0) {
        return InvalidFrame(scene, which + "pair (" + std::to_string(pair.query) + ", " + std::to_string(pair.other) +
                                  ") is out of range");
      }
    }
  }
  return Status::Ok();
}

// A rehearsed frame strengthens an earlier scene and changes nothing else
// in the index (Decision::rehearsal).
Status ValidateRehearsal(const Decision& decision) {
  if (!decision.rehearsal) return Status::Ok();
  const StoredScene& scene = decision.scene;
  const Decision::Rehearsal& r = *decision.rehearsal;
  const std::string which = "rehearsed into scene " + std::to_string(r.into.value) + ": ";
  if (r.into.value < 1 || r.into >= scene.id) return InvalidFrame(scene, which + "not an earlier scene");
  if (!(r.overlap >= 0.0 && r.overlap <= 1.0)) return InvalidFrame(scene, which + "overlap must be in [0, 1]");
  const bool indexes = std::find(decision.index_object.begin(), decision.index_object.end(), true) !=
                       decision.index_object.end();
  if (indexes || !decision.promoted.empty() || !decision.landmark_of.empty()) {
    return InvalidFrame(scene, which + "a rehearsed frame has no index object, promotion or landmark");
  }
  for (const Loop& loop : decision.loops) {
    if (loop.scene == r.into) return InvalidFrame(scene, which + "a loop onto the scene it is rehearsed into");
    if (!loop.pairs.empty()) return InvalidFrame(scene, which + "a loop with object pairs (its objects are not stored)");
  }
  return Status::Ok();
}

}  // namespace

Result<FrameLandmarks> ValidateFrame(const FrameRecord& frame) {
  if (Status s = ValidateScene(frame.decision.scene); !s.ok()) return s;
  if (!std::isfinite(frame.receive_time)) return InvalidFrame(frame.decision.scene, "receive time is not finite");
  const std::vector<std::uint8_t>& jpeg = frame.thumbnail_jpeg;
  if (!jpeg.empty() && (jpeg.size() < 3 || jpeg[0] != 0xff || jpeg[1] != 0xd8 || jpeg[2] != 0xff)) {
    return InvalidFrame(frame.decision.scene, "thumbnail is not a JPEG");
  }
  if (Status s = ValidateLoops(frame.decision); !s.ok()) return s;
  if (Status s = ValidateRehearsal(frame.decision); !s.ok()) return s;
  return ValidateLandmarks(frame.decision);
}

}  // namespace placerec::storage
