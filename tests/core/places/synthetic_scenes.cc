#include "tests/core/places/synthetic_scenes.h"

#include <algorithm>

#include <gtest/gtest.h>

namespace placerec {

SalientObject RandomObject(std::mt19937& rng, int n) {
  SalientObject o;
  std::uniform_int_distribution<int> value(0, 120);
  std::uniform_real_distribution<float> pos(0.0f, 700.0f);
  o.descriptors.create(n, 128, CV_32F);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < 128; ++c) o.descriptors.at<float>(r, c) = static_cast<float>(value(rng));
    o.keypoints.emplace_back(cv::Point2f(pos(rng), pos(rng)), 3.0f);
  }
  o.bbox = cv::Rect(10, 10, 50, 50);
  o.area = 2500.0;
  o.saliency = 0.9;
  return o;
}

SalientObject Reobserve(const SalientObject& o, std::mt19937& rng) {
  SalientObject seen = o;
  seen.descriptors = o.descriptors.clone();
  std::uniform_int_distribution<int> noise(-3, 3);
  for (int r = 0; r < seen.descriptors.rows; ++r) {
    for (int c = 0; c < 128; ++c) {
      float& v = seen.descriptors.at<float>(r, c);
      v = std::max(0.0f, v + static_cast<float>(noise(rng)));
    }
  }
  return seen;
}

SceneDescription SceneOf(std::vector<SalientObject> objects) {
  SceneDescription s;
  s.image_size = cv::Size(768, 512);
  s.salient_objects = std::move(objects);
  for (const SalientObject& o : s.salient_objects) s.sift_kept += o.descriptors.rows;
  s.sift_total = s.sift_kept * 3;
  return s;
}

SceneDescription ViewOf(const std::vector<SalientObject>& place, int first, int count, std::mt19937& rng) {
  std::vector<SalientObject> objects;
  for (int i = first; i < first + count; ++i) objects.push_back(Reobserve(place[static_cast<std::size_t>(i)], rng));
  return SceneOf(std::move(objects));
}

Decision DecideAndApply(PlaceDatabase& db, const SceneDescription& scene, const std::string& robot, double t) {
  Result<Decision> d = db.Decide(scene, RobotId{robot}, t);
  EXPECT_TRUE(d.ok()) << d.status().ToString();
  db.Apply(*d);
  return *d;
}

PlaceDatabaseOptions StoringEveryFrame() {
  PlaceDatabaseOptions options;
  options.rehearsal.enabled = false;
  return options;
}

}  // namespace placerec
