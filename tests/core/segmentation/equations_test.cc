// Equation-level tests: eq. (1) uniformity, eq. (2) cylindrical HSV distance
// (with hue wrap-around), eq. (3) saliency, and the 70% split of V_uk.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "core/segmentation/color.h"
#include "core/segmentation/jigsaw.h"
#include "core/segmentation/saliency.h"
#include "core/segmentation/sky_ground.h"

namespace placerec {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Eq1Uniformity, IsExpOfMinusAlphaTimesDensity) {
  EXPECT_DOUBLE_EQ(Uniformity(0, 1000.0, 40.0), 1.0);
  EXPECT_NEAR(Uniformity(5, 10000.0, 40.0), std::exp(-40.0 * 5 / 10000.0), 1e-12);
  EXPECT_LT(Uniformity(10, 1000.0, 40.0), Uniformity(5, 1000.0, 40.0));
  EXPECT_DOUBLE_EQ(Uniformity(3, 0.0, 40.0), 0.0);  // no area: never uniform
}

TEST(Eq1Uniformity, ThresholdPointIsMinusLnThresholdOverAlpha) {
  // uniform > 0.98  <=>  n/s < -ln(0.98)/alpha
  const double alpha = 40.0;
  const double limit = -std::log(0.98) / alpha;
  const double area = 100000.0;
  const int below = static_cast<int>(std::floor(limit * area)) - 1;
  const int above = static_cast<int>(std::ceil(limit * area)) + 1;
  EXPECT_GT(Uniformity(below, area, alpha), 0.98);
  EXPECT_LT(Uniformity(above, area, alpha), 0.98);
}

TEST(Eq2CylindricalDistance, IdenticalColoursAreZero) {
  const Hsv c{1.0, 0.5, 0.7};
  EXPECT_NEAR(CylindricalDistance(c, c), 0.0, 1e-12);
}

TEST(Eq2CylindricalDistance, MatchesTheFormula) {
  const Hsv a{0.3, 0.8, 0.6};
  const Hsv b{1.9, 0.4, 0.2};
  const double expected = std::sqrt(0.4 * 0.4 + 0.64 + 0.16 - 2 * 0.8 * 0.4 * std::cos(0.3 - 1.9));
  EXPECT_NEAR(CylindricalDistance(a, b), expected, 1e-12);
}

TEST(Eq2CylindricalDistance, HueWrapsAround) {
  // 6 degrees either side of 0 are 12 degrees apart, not 348.
  const double d = 6.0 * kPi / 180.0;
  const Hsv a{d, 1.0, 0.5};
  const Hsv b{2.0 * kPi - d, 1.0, 0.5};
  const Hsv c{0.0, 1.0, 0.5};
  const Hsv e{2.0 * d, 1.0, 0.5};
  EXPECT_NEAR(CylindricalDistance(a, b), CylindricalDistance(c, e), 1e-12);
  EXPECT_NEAR(CylindricalDistance(a, b), 2.0 * std::sin(d), 1e-12);  // the chord
}

TEST(Eq2CylindricalDistance, OppositeHuesAndGreys) {
  EXPECT_NEAR(CylindricalDistance({0.0, 1.0, 0.5}, {kPi, 1.0, 0.5}), 2.0, 1e-12);
  // Without saturation the hue does not matter: only the value differs.
  EXPECT_NEAR(CylindricalDistance({0.0, 0.0, 0.2}, {2.0, 0.0, 0.7}), 0.5, 1e-12);
}

TEST(Eq2CylindricalDistance, IsEuclideanInCylinderCoordinates) {
  const Hsv a{5.9, 0.7, 0.9};
  const Hsv b{0.2, 0.3, 0.1};
  const cv::Vec3f pa = HsvToCylinder(a);
  const cv::Vec3f pb = HsvToCylinder(b);
  EXPECT_NEAR(cv::norm(pa - pb), CylindricalDistance(a, b), 1e-6);
}

TEST(MeanHsv, HueIsAveragedAsAnAngle) {
  MeanHsvAccumulator mean;
  mean.Add(HsvToCylinder({350.0 * kPi / 180.0, 1.0, 0.5}));
  mean.Add(HsvToCylinder({10.0 * kPi / 180.0, 1.0, 0.5}));
  const Hsv m = mean.Mean();
  const double hue = m.hue > kPi ? m.hue - 2.0 * kPi : m.hue;  // near 0, not 180 degrees
  EXPECT_NEAR(hue, 0.0, 1e-6);
  EXPECT_NEAR(m.saturation, 1.0, 1e-6);
  EXPECT_NEAR(m.value, 0.5, 1e-6);
}

TEST(MeanHsv, GreyPixelsDoNotPullTheHue) {
  MeanHsvAccumulator mean;
  mean.Add(HsvToCylinder({2.0, 0.8, 0.5}));
  mean.Add(HsvToCylinder({0.0, 0.0, 0.5}));  // grey: OpenCV reports hue 0
  EXPECT_NEAR(mean.Mean().hue, 2.0, 1e-6);
  EXPECT_NEAR(mean.Mean().saturation, 0.4, 1e-6);
}

TEST(MeanHsv, BgrToCylinderAgreesWithKnownColours) {
  cv::Mat bgr(1, 3, CV_8UC3);
  bgr.at<cv::Vec3b>(0, 0) = {0, 0, 255};    // red: hue 0
  bgr.at<cv::Vec3b>(0, 1) = {255, 0, 0};    // blue: hue 240 degrees
  bgr.at<cv::Vec3b>(0, 2) = {128, 128, 128};  // grey
  const cv::Mat c = BgrToCylinder(bgr);
  EXPECT_NEAR(cv::norm(c.at<cv::Vec3f>(0, 0) - cv::Vec3f(1.0f, 1.0f, 0.0f)), 0.0, 1e-5);
  const float a = static_cast<float>(240.0 * kPi / 180.0);
  EXPECT_NEAR(cv::norm(c.at<cv::Vec3f>(0, 1) - cv::Vec3f(1.0f, std::cos(a), std::sin(a))), 0.0, 1e-5);
  EXPECT_NEAR(cv::norm(c.at<cv::Vec3f>(0, 2) - cv::Vec3f(128.0f / 255.0f, 0.0f, 0.0f)), 0.0, 1e-5);
}

TEST(Eq3Saliency, IsExpOfMinusBetaTimesAreaPerKeypoint) {
  EXPECT_NEAR(Saliency(1000.0, 10, 0.007), std::exp(-0.007 * 100.0), 1e-12);
  EXPECT_DOUBLE_EQ(Saliency(1000.0, 0, 0.007), 0.0);  // no keypoint: not distinctive
  EXPECT_GT(Saliency(1000.0, 20, 0.007), Saliency(1000.0, 10, 0.007));  // more features
  EXPECT_GT(Saliency(500.0, 10, 0.007), Saliency(1000.0, 10, 0.007));   // smaller
}

SuperpixelGraph GraphWithAreas(const std::vector<double>& areas) {
  SuperpixelGraph g;
  for (double a : areas) {
    Superpixel node;
    node.area = a;
    g.nodes.push_back(node);
  }
  g.neighbors.resize(areas.size());
  return g;
}

TEST(LargeSplit, TakesTheFewestLargestOverSeventyPercent) {
  const SuperpixelGraph g = GraphWithAreas({5, 50, 10, 30, 5});
  std::vector<int> large = SelectLarge(g, {0, 1, 2, 3, 4}, 0.70);
  EXPECT_EQ(large, (std::vector<int>{1, 3}));  // 50 + 30 = 80% > 70%
}

TEST(LargeSplit, ExactlySeventyIsNotMoreThanSeventy) {
  const SuperpixelGraph g = GraphWithAreas({70, 20, 10});
  EXPECT_EQ(SelectLarge(g, {0, 1, 2}, 0.70), (std::vector<int>{0, 1}));
}

TEST(LargeSplit, OnlyCandidatesCountAndEmptyIsEmpty) {
  const SuperpixelGraph g = GraphWithAreas({1000, 10, 20, 30});
  EXPECT_EQ(SelectLarge(g, {1, 2, 3}, 0.70), (std::vector<int>{3, 2}));  // 30+20 = 83%
  EXPECT_TRUE(SelectLarge(g, {}, 0.70).empty());
}

}  // namespace
}  // namespace placerec
