// Value types of the place database (Section III.B-C): typed ids, stored
// scenes and objects, loops and the decision taken for one frame.
// Thread-compatible value types.
#pragma once

#include <compare>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace placerec {

// A scene (one frame of one robot) in the database; positive, increasing.
struct SceneId {
  std::int64_t value = 0;
  auto operator<=>(const SceneId&) const = default;
};

// A robot's name as it reports it ("alpha", "r1").
struct RobotId {
  std::string value;
  auto operator<=>(const RobotId&) const = default;
};

// One salient object of one scene: the scene and the object's position in
// that scene's object list.
struct ObjectKey {
  SceneId scene;
  int index = 0;
  auto operator<=>(const ObjectKey&) const = default;
};

// A landmark of the range tree is named by the object that founded it.
using LandmarkId = ObjectKey;

// A salient object as the database keeps it: what step 5 compares and a
// landmark is matched by. Descriptors are SIFT's 128 values as bytes (OpenCV's
// float descriptors hold integers 0..255, so nothing is lost).
struct StoredObject {
  cv::Rect bbox;                        // full-resolution image coordinates
  double area = 0.0;                    // pixels
  double saliency = 0.0;                // eq. (3)
  std::vector<cv::Point2f> keypoints;   // keypoint positions, one per descriptor row
  cv::Mat descriptors;                  // CV_8U, one 128-byte row per keypoint
  int sift_count() const { return descriptors.rows; }
};

// A scene as the database keeps it.
struct StoredScene {
  SceneId id;
  RobotId robot;
  double capture_time = 0.0;         // seconds, the time the frame carries
  cv::Size image_size;
  int sift_total = 0;                // keypoints detected in the frame
  std::vector<StoredObject> objects; // O_c: its salient objects
  int weight = 1;                    // frames of this place: 1 + those rehearsed into it (place_database.h)
  double last_seen = 0.0;            // capture time of the latest of them, seconds
};

// A matched pair of objects: index in the query scene, index in the other.
struct ObjectPair {
  int query = 0;
  int other = 0;
  int correspondences = 0;  // descriptor matches that passed the ratio test
  auto operator<=>(const ObjectPair&) const = default;
};

// A loop: the current scene is the same place as an earlier one (step 5).
struct Loop {
  SceneId scene;                  // the earlier scene m
  RobotId robot;                  // its robot
  double capture_time = 0.0;      // t_m
  double score = 0.0;             // fraction of O_c matched in O_m, in [0, 1]
  std::vector<ObjectPair> pairs;  // the matched objects
  int inliers = -1;               // geometric check inliers; -1 when not run
};

// Hash support for the typed ids.
struct SceneIdHash {
  std::size_t operator()(const SceneId& id) const { return std::hash<std::int64_t>()(id.value); }
};
struct ObjectKeyHash {
  std::size_t operator()(const ObjectKey& k) const {
    return std::hash<std::int64_t>()(k.scene.value * 1024 + k.index);
  }
};

}  // namespace placerec
