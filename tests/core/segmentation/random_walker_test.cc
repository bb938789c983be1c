#include "core/segmentation/random_walker.h"

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/segmentation/color.h"
#include "core/segmentation/superpixel_graph.h"
#include "core/segmentation/superpixels.h"

namespace placerec {
namespace {

constexpr int kWidth = 96;
constexpr int kHeight = 64;
constexpr int kStripeWidth = 16;
constexpr int kStripes = kWidth / kStripeWidth;  // 6, labels 0..5 from left to right

// An image, its hand-made segmentation and everything a walker is made from.
struct Scene {
  cv::Mat bgr;
  SuperpixelSegmentation segmentation;
  cv::Mat cylinder;
  SuperpixelGraph graph;
};

// The left half painted `left`, the right half `right`, segmented into
// vertical stripes of kStripeWidth pixels.
Scene StripeScene(const cv::Scalar& left, const cv::Scalar& right) {
  Scene scene;
  scene.bgr = cv::Mat(kHeight, kWidth, CV_8UC3, right);
  scene.bgr.colRange(0, kWidth / 2).setTo(left);
  scene.segmentation.labels = cv::Mat(kHeight, kWidth, CV_32S);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) scene.segmentation.labels.at<int>(y, x) = x / kStripeWidth;
  }
  scene.segmentation.count = kStripes;
  return scene;
}

void Finish(Scene& scene) {
  scene.cylinder = BgrToCylinder(scene.bgr);
  scene.graph = BuildSuperpixelGraph(scene.segmentation, scene.cylinder,
                                     std::vector<cv::KeyPoint>{}, scene.bgr.size());
}

// Foreground on stripe 0, background on the last superpixel stripe 5.
std::vector<SeedLabel> EndSeeds(int count) {
  std::vector<SeedLabel> seeds(static_cast<std::size_t>(count), SeedLabel::kUnseeded);
  seeds[0] = SeedLabel::kForeground;
  seeds[kStripes - 1] = SeedLabel::kBackground;
  return seeds;
}

const cv::Scalar kRed(30, 30, 220);
const cv::Scalar kBlue(220, 60, 20);
const cv::Scalar kGrey(128, 128, 128);

struct ModeCase {
  std::string name;
  RandomWalkGraphMode mode;
  int lattice_max_side;
};

class RandomWalkerModeTest : public testing::TestWithParam<ModeCase> {
 protected:
  RandomWalkOptions Options() const {
    RandomWalkOptions options;
    options.mode = GetParam().mode;
    options.lattice_max_side = GetParam().lattice_max_side;
    return options;
  }

  Result<std::vector<double>> Run(const Scene& scene, const std::vector<SeedLabel>& seeds) const {
    std::unique_ptr<RandomWalker> walker =
        MakeRandomWalker(Options(), scene.graph, scene.segmentation, scene.cylinder);
    return walker->SuperpixelProbabilities(seeds);
  }
};

TEST_P(RandomWalkerModeTest, SameColourStripesFollowTheirSeed) {
  Scene scene = StripeScene(kRed, kBlue);
  Finish(scene);
  Result<std::vector<double>> p = Run(scene, EndSeeds(kStripes));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  ASSERT_EQ(p->size(), static_cast<std::size_t>(kStripes));
  EXPECT_EQ((*p)[0], 1.0);
  EXPECT_EQ((*p)[5], 0.0);
  EXPECT_GT((*p)[1], 0.9);
  EXPECT_GT((*p)[2], 0.9);
  EXPECT_LT((*p)[3], 0.1);
  EXPECT_LT((*p)[4], 0.1);
}

TEST_P(RandomWalkerModeTest, UniformImageFallsOffWithDistance) {
  Scene scene = StripeScene(kGrey, kGrey);
  Finish(scene);
  Result<std::vector<double>> p = Run(scene, EndSeeds(kStripes));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  for (int i = 0; i + 1 < kStripes; ++i) {
    EXPECT_GT((*p)[i], (*p)[i + 1]) << "stripes " << i << " and " << i + 1;
  }
}

TEST_P(RandomWalkerModeTest, ResultsAreProbabilities) {
  Scene scene = StripeScene(kRed, kBlue);
  cv::randu(scene.bgr, cv::Scalar::all(0), cv::Scalar::all(255));  // arbitrary colours
  Finish(scene);
  std::vector<SeedLabel> seeds(kStripes, SeedLabel::kUnseeded);
  seeds[3] = SeedLabel::kForeground;
  seeds[1] = SeedLabel::kBackground;
  Result<std::vector<double>> p = Run(scene, seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ((*p)[3], 1.0);
  EXPECT_EQ((*p)[1], 0.0);
  for (const double v : *p) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.0);
  }
}

TEST_P(RandomWalkerModeTest, RejectsBadSeeds) {
  Scene scene = StripeScene(kRed, kBlue);
  Finish(scene);
  std::unique_ptr<RandomWalker> walker =
      MakeRandomWalker(Options(), scene.graph, scene.segmentation, scene.cylinder);
  const std::vector<SeedLabel> too_few(kStripes - 1, SeedLabel::kForeground);
  EXPECT_EQ(walker->SuperpixelProbabilities(too_few).status().code(), StatusCode::kInvalidArgument);
  std::vector<SeedLabel> no_background(kStripes, SeedLabel::kUnseeded);
  no_background[0] = SeedLabel::kForeground;
  EXPECT_EQ(walker->SuperpixelProbabilities(no_background).status().code(),
            StatusCode::kInvalidArgument);
  std::vector<SeedLabel> no_foreground(kStripes, SeedLabel::kUnseeded);
  no_foreground[0] = SeedLabel::kBackground;
  EXPECT_EQ(walker->SuperpixelProbabilities(no_foreground).status().code(),
            StatusCode::kInvalidArgument);
  // The walker stays usable after rejecting a call.
  EXPECT_TRUE(walker->SuperpixelProbabilities(EndSeeds(kStripes)).ok());
}

TEST_P(RandomWalkerModeTest, InvalidOptionsFailEveryCall) {
  Scene scene = StripeScene(kRed, kBlue);
  Finish(scene);
  RandomWalkOptions options = Options();
  options.beta = -1.0;
  std::unique_ptr<RandomWalker> walker =
      MakeRandomWalker(options, scene.graph, scene.segmentation, scene.cylinder);
  EXPECT_EQ(walker->SuperpixelProbabilities(EndSeeds(kStripes)).status().code(),
            StatusCode::kInvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, RandomWalkerModeTest,
    testing::Values(ModeCase{"SuperpixelGraph", RandomWalkGraphMode::kSuperpixelGraph, 128},
                    ModeCase{"PixelLatticeFull", RandomWalkGraphMode::kPixelLattice, 128},
                    ModeCase{"PixelLatticeDownscaled", RandomWalkGraphMode::kPixelLattice, 32}),
    [](const testing::TestParamInfo<ModeCase>& mode_info) { return mode_info.param.name; });

TEST(RandomWalkOptionsTest, Validate) {
  EXPECT_TRUE(RandomWalkOptions{}.Validate().ok());
  const auto code = [](auto mutate) {
    RandomWalkOptions options;
    mutate(options);
    return options.Validate().code();
  };
  constexpr StatusCode kBad = StatusCode::kInvalidArgument;
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.beta = 0.0; }), kBad);
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.beta = -3.0; }), kBad);
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.beta = std::numeric_limits<double>::quiet_NaN(); }),
            kBad);
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.min_relative_weight = 0.0; }), kBad);
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.min_relative_weight = 1.0; }), kBad);
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.lattice_max_side = 7; }), kBad);
  EXPECT_EQ(code([](RandomWalkOptions& o) { o.lattice_max_side = 8; }), StatusCode::kOk);
}

// 0 - 1 - 2 in one colour, with boundary lengths 1 and 3: weighted by the
// boundary the conductances are 1 and 3, so node 1's potential is 1/(1+3).
TEST(RandomWalkerSuperpixelTest, BoundaryLengthActsAsConductance) {
  SuperpixelGraph graph;
  graph.nodes.resize(3);
  graph.neighbors = {{{1, 1}}, {{0, 1}, {2, 3}}, {{1, 3}}};
  graph.image_size = cv::Size(3, 1);
  const std::vector<SeedLabel> seeds = {SeedLabel::kForeground, SeedLabel::kUnseeded,
                                        SeedLabel::kBackground};
  const SuperpixelSegmentation unused_segmentation;
  const cv::Mat unused_cylinder;
  for (const bool by_boundary : {true, false}) {
    RandomWalkOptions options;
    options.weight_by_boundary = by_boundary;
    std::unique_ptr<RandomWalker> walker =
        MakeRandomWalker(options, graph, unused_segmentation, unused_cylinder);
    Result<std::vector<double>> p = walker->SuperpixelProbabilities(seeds);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    EXPECT_NEAR((*p)[1], by_boundary ? 0.25 : 0.5, 1e-9) << "weight_by_boundary " << by_boundary;
  }
}

TEST(RandomWalkerSuperpixelTest, UniformStripesAreAPath) {
  Scene scene = StripeScene(kGrey, kGrey);
  Finish(scene);
  std::unique_ptr<RandomWalker> walker =
      MakeRandomWalker(RandomWalkOptions{}, scene.graph, scene.segmentation, scene.cylinder);
  Result<std::vector<double>> p = walker->SuperpixelProbabilities(EndSeeds(kStripes));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  for (int i = 0; i < kStripes; ++i) {
    EXPECT_NEAR((*p)[i], 1.0 - static_cast<double>(i) / (kStripes - 1), 1e-9) << "stripe " << i;
  }
}

TEST(RandomWalkerSuperpixelTest, BadGraphIsInvalidArgument) {
  SuperpixelGraph graph;
  graph.nodes.resize(2);
  graph.neighbors = {{{5, 1}}, {}};
  const std::vector<SeedLabel> seeds = {SeedLabel::kForeground, SeedLabel::kBackground};
  const SuperpixelSegmentation unused_segmentation;
  const cv::Mat unused_cylinder;
  std::unique_ptr<RandomWalker> walker =
      MakeRandomWalker(RandomWalkOptions{}, graph, unused_segmentation, unused_cylinder);
  EXPECT_EQ(walker->SuperpixelProbabilities(seeds).status().code(), StatusCode::kInvalidArgument);
}

RandomWalkOptions LatticeOptions(int max_side) {
  RandomWalkOptions options;
  options.mode = RandomWalkGraphMode::kPixelLattice;
  options.lattice_max_side = max_side;
  return options;
}

// A one-pixel superpixel (label 6) inside stripe 1 vanishes from a lattice at
// a quarter of the resolution (nearest neighbour keeps every 4th column only);
// it then takes the probability of the lattice pixel under its centroid.
TEST(RandomWalkerLatticeTest, TinySuperpixelUsesCentroidPixel) {
  Scene scene = StripeScene(kRed, kBlue);
  scene.segmentation.labels.at<int>(33, 17) = kStripes;
  scene.segmentation.count = kStripes + 1;
  Finish(scene);
  std::unique_ptr<RandomWalker> walker = MakeRandomWalker(
      LatticeOptions(kWidth / 4), scene.graph, scene.segmentation, scene.cylinder);
  Result<std::vector<double>> p = walker->SuperpixelProbabilities(EndSeeds(kStripes + 1));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_GT((*p)[kStripes], 0.9);
  EXPECT_NEAR((*p)[kStripes], (*p)[1], 0.05);

  // Seeded, it is exactly its seed, and its seed reaches the lattice.
  std::vector<SeedLabel> seeds(kStripes + 1, SeedLabel::kUnseeded);
  seeds[kStripes] = SeedLabel::kForeground;
  seeds[kStripes - 1] = SeedLabel::kBackground;
  p = walker->SuperpixelProbabilities(seeds);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ((*p)[kStripes], 1.0);
  EXPECT_GT((*p)[1], 0.5);  // the red half around the seed follows it
  EXPECT_LT((*p)[4], 0.1);
}

TEST(RandomWalkerLatticeTest, BadImagesAreInvalidArgument) {
  Scene scene = StripeScene(kRed, kBlue);
  Finish(scene);
  const std::vector<SeedLabel> seeds = EndSeeds(kStripes);
  {
    std::unique_ptr<RandomWalker> walker =
        MakeRandomWalker(LatticeOptions(128), scene.graph, scene.segmentation, scene.bgr);
    EXPECT_EQ(walker->SuperpixelProbabilities(seeds).status().code(),
              StatusCode::kInvalidArgument);
  }
  {
    SuperpixelSegmentation wrong_labels = scene.segmentation;
    wrong_labels.labels = cv::Mat(kHeight, kWidth, CV_32S, cv::Scalar(kStripes));
    std::unique_ptr<RandomWalker> walker =
        MakeRandomWalker(LatticeOptions(128), scene.graph, wrong_labels, scene.cylinder);
    EXPECT_EQ(walker->SuperpixelProbabilities(seeds).status().code(),
              StatusCode::kInvalidArgument);
  }
  {
    const cv::Mat small_cylinder = scene.cylinder.rowRange(0, kHeight / 2);
    std::unique_ptr<RandomWalker> walker =
        MakeRandomWalker(LatticeOptions(128), scene.graph, scene.segmentation, small_cylinder);
    EXPECT_EQ(walker->SuperpixelProbabilities(seeds).status().code(),
              StatusCode::kInvalidArgument);
  }
}

}  // namespace
}  // namespace placerec
