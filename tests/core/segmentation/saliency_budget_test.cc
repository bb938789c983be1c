// The adaptive saliency (SaliencyOptions::Selection::kBudget) on photos of
// every kind at hand: the Strecha facades, the corridor's 160x120 indoor
// frames, and the sample photographs Debian's python3-skimage ships
// (people, animals, objects, scenes). Each frame must keep a bounded share
// of its SIFT descriptors and, when it has keypoints enough, several
// salient objects: a frame with none can never close a loop, one that keeps
// nearly all throws the storage saving away.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/segmentation/pipeline.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

// Debian's python3-skimage (installed by scripts/setup.sh): its photographs
// of people, animals, objects and scenes (not its microscopy, astronomy and
// test patterns).
constexpr const char* kSkimageData = "/usr/lib/python3/dist-packages/skimage/data";
constexpr const char* kSkimagePhotos[] = {"astronaut.png", "chelsea.png", "coffee.png", "rocket.jpg",
                                          "motorcycle_left.png", "motorcycle_right.png", "camera.png",
                                          "moon.png"};

struct FrameShare {
  std::string path;
  int keypoints = 0;
  int objects = 0;
  double share = 0.0;  // descriptors kept / detected
};

std::vector<std::string> Files(const std::filesystem::path& dir, const std::string& extension) {
  std::vector<std::string> paths;
  if (!std::filesystem::is_directory(dir)) return paths;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == extension) paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

std::vector<FrameShare> Measure(const std::vector<std::string>& paths) {
  Pipeline pipeline(PipelineOptions{});
  std::vector<FrameShare> shares;
  for (const std::string& path : paths) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(path));
    EXPECT_TRUE(scene.ok()) << path << ": " << scene.status().ToString();
    if (!scene.ok()) continue;
    const double share = scene->sift_total > 0 ? static_cast<double>(scene->sift_kept) / scene->sift_total : 0.0;
    shares.push_back({path, scene->sift_total, static_cast<int>(scene->salient_objects.size()), share});
  }
  return shares;
}

double Percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const std::size_t at = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
  return values[at];
}

// The bounds: 5th to 95th percentile of the kept share inside 15% to
// 50%, and no frame with >= 200 keypoints left with fewer than 3 objects.
void ExpectBounded(const char* set, const std::vector<FrameShare>& frames) {
  constexpr double kMinP5 = 0.15;
  constexpr int kMinObjects = 3;
  ASSERT_FALSE(frames.empty()) << set;
  std::vector<double> shares, objects;
  for (const FrameShare& f : frames) {
    shares.push_back(f.share);
    objects.push_back(f.objects);
    if (f.keypoints >= 200) {
      EXPECT_GE(f.objects, kMinObjects) << f.path << ": " << f.keypoints << " keypoints";
    }
  }
  const double p5 = Percentile(shares, 0.05), p50 = Percentile(shares, 0.5), p95 = Percentile(shares, 0.95);
  std::printf("%-10s %3zu frames: kept share p5 %.1f%% median %.1f%% p95 %.1f%%; salient objects p5 %.0f median %.0f "
              "p95 %.0f\n",
              set, frames.size(), 100 * p5, 100 * p50, 100 * p95, Percentile(objects, 0.05),
              Percentile(objects, 0.5), Percentile(objects, 0.95));
  EXPECT_GE(p5, kMinP5) << set;
  EXPECT_LE(p95, 0.50) << set;
}

TEST(SaliencyBudget, HoldsOnTheStrechaFacades) {
  PLACEREC_REQUIRE_DATA();
  std::vector<std::string> paths;
  for (const char* set : {"castle-P30", "Herz-Jesus-P25", "fountain-P11"}) {
    for (std::string& p : testing::StrechaImages(std::string("strecha-768/") + set)) paths.push_back(std::move(p));
  }
  ASSERT_EQ(paths.size(), 66u);
  ExpectBounded("strecha", Measure(paths));
}

TEST(SaliencyBudget, HoldsOnTheCorridorFrames) {
  PLACEREC_REQUIRE_DATA();
  const std::filesystem::path root = *testing::DataRoot();
  std::vector<std::string> paths = Files(root / "corridor" / "ref", ".jpg");
  for (std::string& p : Files(root / "corridor" / "query", ".jpg")) paths.push_back(std::move(p));
  ASSERT_EQ(paths.size(), 222u);
  ExpectBounded("corridor", Measure(paths));
}

// What holds the corridor's frames to the bounds: a frame whose pieces are
// too big to be objects (ref/0000043: one piece of 25 superpixels holds 54%
// of its keypoints) gets its objects from their superpixels; without the
// second split it keeps one, and a Strecha frame, which has objects
// enough, is judged the same either way.
TEST(SaliencyBudget, OversizedPiecesAreSplitOnlyWhenTheFrameHasTooFewObjects) {
  PLACEREC_REQUIRE_DATA();
  const std::filesystem::path root = *testing::DataRoot();
  PipelineOptions coarse;
  coarse.saliency.split_pieces = false;
  Pipeline with_split{PipelineOptions{}}, without_split{coarse};
  const auto describe = [](Pipeline& pipeline, const std::filesystem::path& path) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(path.string()));
    EXPECT_TRUE(scene.ok()) << path << ": " << scene.status().ToString();
    return scene.ok() ? std::move(*scene) : SceneDescription{};
  };
  const std::filesystem::path corridor = root / "corridor" / "ref" / "0000043.jpg";
  const SceneDescription split = describe(with_split, corridor);
  const SceneDescription unsplit = describe(without_split, corridor);
  EXPECT_LT(unsplit.salient_objects.size(), 3u);
  EXPECT_GE(split.salient_objects.size(), 3u);
  EXPECT_LE(split.sift_kept, split.sift_total / 2);

  const std::string facade = testing::StrechaImages("strecha-768/castle-P30").front();
  const SceneDescription a = describe(with_split, facade);
  const SceneDescription b = describe(without_split, facade);
  ASSERT_GE(b.salient_objects.size(), 3u);
  EXPECT_EQ(a.salient_objects.size(), b.salient_objects.size());
  EXPECT_EQ(a.sift_kept, b.sift_kept);
}

TEST(SaliencyBudget, HoldsOnSamplePhotographsOfOtherKinds) {
  std::vector<std::string> paths;
  for (const char* name : kSkimagePhotos) {
    const std::filesystem::path p = std::filesystem::path(kSkimageData) / name;
    if (std::filesystem::is_regular_file(p)) paths.push_back(p.string());
  }
  if (paths.empty()) GTEST_SKIP() << "no sample photographs at " << kSkimageData << " (Debian's python3-skimage)";
  ExpectBounded("skimage", Measure(paths));
}

TEST(SaliencyBudget, ThePaperThresholdStaysAvailable) {
  PLACEREC_REQUIRE_DATA();
  PipelineOptions options;
  options.saliency.selection = SaliencyOptions::Selection::kThreshold;
  Pipeline pipeline(options);
  const std::vector<std::string> paths = testing::StrechaImages("strecha-768/castle-P30");
  ASSERT_FALSE(paths.empty());
  Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(paths.front()));
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  for (const SalientObject& o : scene->salient_objects) EXPECT_GT(o.saliency, options.saliency.threshold);
}

}  // namespace
}  // namespace placerec
