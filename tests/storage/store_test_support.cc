#include "tests/storage/store_test_support.h"

#include <cstdlib>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "core/segmentation/pipeline.h"
#include "tests/test_data.h"

namespace placerec::testing {

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "placerec-storage-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) ADD_FAILURE() << "mkdtemp failed for " << pattern;
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::vector<std::uint8_t> FileBytes(const std::string& path) { return ReadFileBytes(path); }

void WriteFileBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(static_cast<bool>(out)) << "cannot write " << path;
}

StoredScene RandomScene(SceneId id, const std::string& robot, double t, int objects, int descriptors_per_object,
                        std::mt19937& rng) {
  std::uniform_int_distribution<int> value(0, 255);
  std::uniform_real_distribution<float> position(0.0f, 767.0f);
  StoredScene scene;
  scene.id = id;
  scene.robot = RobotId{robot};
  scene.capture_time = t;
  scene.last_seen = t;
  scene.image_size = cv::Size(768, 512);
  for (int i = 0; i < objects; ++i) {
    StoredObject& o = scene.objects.emplace_back();
    const int n = descriptors_per_object + i;  // counts differ, as real objects' do
    o.descriptors.create(n, 128, CV_8U);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < 128; ++c) o.descriptors.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(value(rng));
      o.keypoints.emplace_back(position(rng), position(rng));
    }
    o.bbox = cv::Rect(10 * i, 20 + i, 40 + i, 50 + 2 * i);
    o.area = 1234.5 + i;
    o.saliency = 0.25 + 0.125 * i;
  }
  int kept = 0;
  for (const StoredObject& o : scene.objects) kept += o.descriptors.rows;
  scene.sift_total = 3 * kept + 7;
  return scene;
}

Decision PlainDecision(StoredScene scene) {
  Decision d;
  d.index_object.assign(scene.objects.size(), false);
  d.scene = std::move(scene);
  return d;
}

Decision FoundingDecision(StoredScene scene) {
  Decision d = PlainDecision(std::move(scene));
  for (std::size_t i = 0; i < d.scene.objects.size(); ++i) {
    d.index_object[i] = true;
    const ObjectKey key{d.scene.id, static_cast<int>(i)};
    d.landmark_of.emplace_back(key, key);
  }
  return d;
}

std::vector<std::uint8_t> FakeJpeg(std::size_t bytes, std::uint8_t fill) {
  std::vector<std::uint8_t> jpeg(std::max<std::size_t>(bytes, 4), fill);
  jpeg[0] = 0xff;
  jpeg[1] = 0xd8;
  jpeg[2] = 0xff;
  return jpeg;
}

SqliteStoreOptions OptionsAt(const std::string& path) {
  SqliteStoreOptions options;
  options.path = path;
  return options;
}

std::unique_ptr<Store> OpenStore(const SqliteStoreOptions& options) {
  Result<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  EXPECT_TRUE(store.ok()) << store.status().ToString();
  return store.ok() ? std::move(*store) : nullptr;
}

std::vector<Decision> ReadAll(Store& store) {
  std::vector<Decision> decisions;
  const Status s = store.ForEachDecision([&](Decision&& d) {
    decisions.push_back(std::move(d));
    return Status::Ok();
  });
  EXPECT_TRUE(s.ok()) << s.ToString();
  return decisions;
}

std::vector<SceneDescription> DescribePhotos(const std::string& set, int count) {
  std::vector<SceneDescription> scenes;
  std::vector<std::string> paths = StrechaImages("strecha-768/" + set);
  if (count >= 0 && paths.size() > static_cast<std::size_t>(count)) paths.resize(static_cast<std::size_t>(count));
  Pipeline pipeline(PipelineOptions{});
  for (const std::string& path : paths) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(ReadFileBytes(path));
    EXPECT_TRUE(scene.ok()) << path << ": " << scene.status().ToString();
    if (scene.ok()) scenes.push_back(std::move(*scene));
  }
  return scenes;
}

void ExpectSameScene(const StoredScene& expected, const StoredScene& actual) {
  EXPECT_EQ(actual.id, expected.id);
  EXPECT_EQ(actual.robot, expected.robot);
  EXPECT_EQ(actual.capture_time, expected.capture_time);
  EXPECT_EQ(actual.image_size, expected.image_size);
  EXPECT_EQ(actual.sift_total, expected.sift_total);
  EXPECT_EQ(actual.weight, expected.weight) << "scene " << expected.id.value;
  EXPECT_EQ(actual.last_seen, expected.last_seen) << "scene " << expected.id.value;
  ASSERT_EQ(actual.objects.size(), expected.objects.size()) << "scene " << expected.id.value;
  for (std::size_t i = 0; i < expected.objects.size(); ++i) {
    const StoredObject& e = expected.objects[i];
    const StoredObject& a = actual.objects[i];
    SCOPED_TRACE("scene " + std::to_string(expected.id.value) + " object " + std::to_string(i));
    EXPECT_EQ(a.bbox, e.bbox);
    EXPECT_EQ(a.area, e.area);
    EXPECT_EQ(a.saliency, e.saliency);
    EXPECT_EQ(a.keypoints, e.keypoints);
    ASSERT_EQ(a.descriptors.rows, e.descriptors.rows);
    if (e.descriptors.rows == 0) continue;
    ASSERT_EQ(a.descriptors.type(), CV_8U);
    ASSERT_EQ(a.descriptors.cols, 128);
    EXPECT_EQ(cv::norm(a.descriptors, e.descriptors, cv::NORM_INF), 0.0) << "descriptor bytes differ";
  }
}

void ExpectSameLoop(const Loop& expected, const Loop& actual) {
  EXPECT_EQ(actual.scene, expected.scene);
  EXPECT_EQ(actual.robot, expected.robot);
  EXPECT_EQ(actual.capture_time, expected.capture_time);
  EXPECT_EQ(actual.score, expected.score);
  EXPECT_EQ(actual.pairs, expected.pairs);
  EXPECT_EQ(actual.inliers, expected.inliers);
}

void ExpectSameDecision(const Decision& expected, const Decision& actual) {
  SCOPED_TRACE("decision of scene " + std::to_string(expected.scene.id.value));
  ExpectSameScene(expected.scene, actual.scene);
  EXPECT_EQ(actual.index_object, expected.index_object);
  EXPECT_EQ(actual.promoted, expected.promoted);
  EXPECT_EQ(actual.landmark_of, expected.landmark_of);
  ASSERT_EQ(actual.loops.size(), expected.loops.size());
  for (std::size_t k = 0; k < expected.loops.size(); ++k) ExpectSameLoop(expected.loops[k], actual.loops[k]);
}

}  // namespace placerec::testing
