// Grouping on images the test draws itself: textured objects on a plain sky
// and ground must come out as sky, ground and one region per object; an
// object made of two differently coloured parts against a very different
// background must come out as one region.
#include <map>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/segmentation/pipeline.h"

namespace placerec {
namespace {

constexpr int kWidth = 768;
constexpr int kHeight = 512;
const cv::Scalar kSky(235, 206, 135);    // light blue (BGR)
const cv::Scalar kGround(60, 110, 70);   // dark green

// A scene drawn on sky over ground, with a mask per object.
struct DrawnScene {
  cv::Mat image;
  std::vector<cv::Mat> masks;  // CV_8U, full resolution, one per object
};

DrawnScene SkyAndGround(int horizon) {
  DrawnScene s;
  s.image.create(kHeight, kWidth, CV_8UC3);
  s.image.rowRange(0, horizon).setTo(kSky);
  s.image.rowRange(horizon, kHeight).setTo(kGround);
  return s;
}

// Fills `rect` with `base` and scatters blobs of a darker shade of it, so SIFT
// finds keypoints inside and the superpixels split the object into pieces.
void DrawTexturedObject(DrawnScene& s, const cv::Rect& rect, const cv::Scalar& base, cv::RNG& rng) {
  s.image(rect).setTo(base);
  const cv::Scalar dark = base * 0.55;
  for (int i = 0; i < rect.area() / 150; ++i) {
    const cv::Point c(rng.uniform(rect.x + 6, rect.x + rect.width - 6),
                      rng.uniform(rect.y + 6, rect.y + rect.height - 6));
    cv::circle(s.image, c, rng.uniform(2, 6), dark, cv::FILLED);
  }
  cv::Mat mask = cv::Mat::zeros(kHeight, kWidth, CV_8U);
  mask(rect).setTo(255);
  s.masks.push_back(mask);
}

// Region of each full-resolution pixel.
cv::Mat RegionImage(const SceneDescription& scene) {
  cv::Mat regions(scene.superpixel_labels.size(), CV_32S);
  for (int y = 0; y < regions.rows; ++y) {
    for (int x = 0; x < regions.cols; ++x) {
      regions.at<int>(y, x) = scene.region_of[static_cast<std::size_t>(scene.superpixel_labels.at<int>(y, x))];
    }
  }
  cv::Mat full;
  cv::resize(regions, full, scene.image_size, 0, 0, cv::INTER_NEAREST);
  return full;
}

// The region covering most of `mask`, and the share of the mask it covers.
std::pair<int, double> DominantRegion(const cv::Mat& regions, const cv::Mat& mask) {
  std::map<int, int> counts;
  int total = 0;
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (mask.at<std::uint8_t>(y, x) == 0) continue;
      ++counts[regions.at<int>(y, x)];
      ++total;
    }
  }
  std::pair<int, double> best{-1, 0.0};
  for (const auto& [region, n] : counts) {
    if (n > best.second * total) best = {region, static_cast<double>(n) / total};
  }
  return best;
}

double RegionShareInside(const cv::Mat& regions, int region, const cv::Mat& mask) {
  int inside = 0, all = 0;
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (regions.at<int>(y, x) != region) continue;
      ++all;
      inside += mask.at<std::uint8_t>(y, x) != 0;
    }
  }
  return all == 0 ? 0.0 : static_cast<double>(inside) / all;
}

int CountKind(const SceneDescription& scene, RegionKind kind) {
  int n = 0;
  for (const Region& r : scene.regions) n += r.kind == kind;
  return n;
}

SceneDescription DescribeOrDie(const cv::Mat& image, RandomWalkGraphMode mode) {
  PipelineOptions options;
  options.random_walk.mode = mode;
  // These scenes test the grouping: each drawn object holds a third or more
  // of the keypoints, which the saliency stage's keypoint split
  // (SaliencyOptions::max_keypoint_share) would cut into its pieces.
  options.saliency.max_keypoint_share = 1.0;
  EXPECT_TRUE(options.Validate().ok());
  Pipeline pipeline(options);
  Result<SceneDescription> scene = pipeline.Describe(image);
  EXPECT_TRUE(scene.ok()) << scene.status().ToString();
  return scene.ok() ? std::move(*scene) : SceneDescription{};
}

// Each object is one region: it covers >= 90% of the object and lies >= 90%
// inside it; distinct objects get distinct regions.
void ExpectOneRegionPerObject(const DrawnScene& drawn, const SceneDescription& scene) {
  const cv::Mat regions = RegionImage(scene);
  std::vector<int> seen;
  for (std::size_t i = 0; i < drawn.masks.size(); ++i) {
    const auto [region, coverage] = DominantRegion(regions, drawn.masks[i]);
    ASSERT_GE(region, 0);
    EXPECT_EQ(scene.regions[static_cast<std::size_t>(region)].kind, RegionKind::kObject) << "object " << i;
    EXPECT_GE(coverage, 0.90) << "object " << i << " is split";
    EXPECT_GE(RegionShareInside(regions, region, drawn.masks[i]), 0.90)
        << "object " << i << "'s region spills outside it";
    for (int other : seen) EXPECT_NE(other, region) << "two objects share a region";
    seen.push_back(region);
  }
}

class JigsawTest : public ::testing::TestWithParam<RandomWalkGraphMode> {};

TEST_P(JigsawTest, TexturedObjectsOnSkyAndGround) {
  DrawnScene drawn = SkyAndGround(300);
  cv::RNG rng(7);
  DrawTexturedObject(drawn, cv::Rect(60, 180, 150, 200), cv::Scalar(40, 40, 200), rng);    // red
  DrawTexturedObject(drawn, cv::Rect(300, 120, 170, 250), cv::Scalar(30, 200, 230), rng);  // yellow
  DrawTexturedObject(drawn, cv::Rect(560, 200, 140, 160), cv::Scalar(200, 60, 160), rng);  // purple
  const SceneDescription scene = DescribeOrDie(drawn.image, GetParam());
  EXPECT_EQ(CountKind(scene, RegionKind::kSky), 1);
  EXPECT_EQ(CountKind(scene, RegionKind::kGround), 1);
  ExpectOneRegionPerObject(drawn, scene);
  // Salient objects (eq. 3) come only from the drawn objects, never the sky or ground.
  EXPECT_GE(scene.salient_objects.size(), 1u);
  for (const SalientObject& object : scene.salient_objects) {
    const cv::Mat regions = RegionImage(scene);
    bool inside_one = false;
    for (const cv::Mat& mask : drawn.masks) {
      inside_one |= RegionShareInside(regions, object.region, mask) >= 0.9;
    }
    EXPECT_TRUE(inside_one) << "salient object at " << object.bbox << " is not a drawn object";
  }
}

TEST_P(JigsawTest, TwoColouredObjectIsOneRegion) {
  DrawnScene drawn = SkyAndGround(320);
  cv::RNG rng(11);
  // An orange top and a yellow bottom: different from each other, far more
  // different from the blue sky and the green ground.
  DrawTexturedObject(drawn, cv::Rect(250, 100, 260, 130), cv::Scalar(20, 120, 240), rng);
  DrawTexturedObject(drawn, cv::Rect(250, 230, 260, 150), cv::Scalar(40, 210, 230), rng);
  cv::Mat whole = drawn.masks[0] | drawn.masks[1];
  drawn.masks = {whole};
  const SceneDescription scene = DescribeOrDie(drawn.image, GetParam());
  EXPECT_EQ(CountKind(scene, RegionKind::kSky), 1);
  EXPECT_EQ(CountKind(scene, RegionKind::kGround), 1);
  ExpectOneRegionPerObject(drawn, scene);
  EXPECT_GE(scene.jigsaw.merged_pairs, 1);
}

INSTANTIATE_TEST_SUITE_P(BothGraphModes, JigsawTest,
                         ::testing::Values(RandomWalkGraphMode::kSuperpixelGraph,
                                           RandomWalkGraphMode::kPixelLattice),
                         [](const ::testing::TestParamInfo<RandomWalkGraphMode>& mode) {
                           return mode.param == RandomWalkGraphMode::kSuperpixelGraph ? "SuperpixelGraph"
                                                                                      : "PixelLattice";
                         });

}  // namespace
}  // namespace placerec
