// The geometric check's own RANSAC (core/places/homography_ransac.h):
// it finds a known homography among outliers, refuses degenerate point
// sets, gives the same count on every call, and on real step-5 matches
// counts what cv::findHomography's RANSAC counts.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/places/frame_matcher.h"
#include "core/places/homography_ransac.h"
#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

struct Correspondences {
  std::vector<cv::Point2f> from, to;
  int within_threshold = 0;  // of the true homography
};

cv::Point2f Apply(const cv::Matx33d& h, cv::Point2f p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2])};
}

// `inliers` points moved by h with up to 0.5 px of noise, `outliers` paired
// at random, shuffled together, in a 768x512 frame.
Correspondences Make(const cv::Matx33d& h, int inliers, int outliers, unsigned seed, double threshold) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(0, 768), y(0, 512), noise(-0.5f, 0.5f);
  Correspondences c;
  for (int i = 0; i < inliers + outliers; ++i) {
    const cv::Point2f from(x(rng), y(rng));
    const cv::Point2f to = i < inliers ? Apply(h, from) + cv::Point2f(noise(rng), noise(rng)) : cv::Point2f(x(rng), y(rng));
    c.from.push_back(from);
    c.to.push_back(to);
  }
  std::vector<int> order(c.from.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  Correspondences shuffled;
  for (const int i : order) {
    shuffled.from.push_back(c.from[static_cast<std::size_t>(i)]);
    shuffled.to.push_back(c.to[static_cast<std::size_t>(i)]);
    const cv::Point2f d = Apply(h, shuffled.from.back()) - shuffled.to.back();
    shuffled.within_threshold += d.dot(d) <= threshold * threshold;
  }
  return shuffled;
}

int OpenCvInliers(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to, double threshold) {
  cv::Mat mask;
  const cv::Mat h = cv::findHomography(from, to, cv::RANSAC, threshold, mask);
  return h.empty() || mask.empty() ? 0 : cv::countNonZero(mask);
}

// A view turned by 8 degrees, scaled, shifted and tilted.
const cv::Matx33d kPerspective(0.93, -0.13, 40.0, 0.12, 0.95, -25.0, 1.2e-4, -6.0e-5, 1.0);

TEST(HomographyRansac, FindsAKnownHomographyAmongOutliers) {
  HomographyRansacOptions options;
  for (const int inliers : {150, 60}) {
    const Correspondences c = Make(kPerspective, inliers, 200 - inliers, 7u + static_cast<unsigned>(inliers), 3.0);
    const int ours = HomographyInliers(c.from, c.to, options);
    const int opencv = OpenCvInliers(c.from, c.to, 3.0);
    std::printf("%d of 200 moved by H: %d within 3 px of H, ours %d, cv::findHomography %d\n", inliers,
                c.within_threshold, ours, opencv);
    EXPECT_GE(ours, c.within_threshold * 95 / 100);
    EXPECT_LE(ours, c.within_threshold + 3);
    EXPECT_LE(std::abs(ours - opencv), 3);
  }
}

TEST(HomographyRansac, FindsAMirrorImage) {
  const cv::Matx33d mirror(-1.0, 0.0, 768.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
  const Correspondences c = Make(mirror, 80, 40, 11u, 3.0);
  EXPECT_GE(HomographyInliers(c.from, c.to, HomographyRansacOptions{}), c.within_threshold * 95 / 100);
}

TEST(HomographyRansac, RandomPairsGiveFewInliers) {
  const Correspondences c = Make(kPerspective, 0, 200, 3u, 3.0);
  const int ours = HomographyInliers(c.from, c.to, HomographyRansacOptions{});
  std::printf("200 random pairs: ours %d, cv::findHomography %d\n", ours, OpenCvInliers(c.from, c.to, 3.0));
  EXPECT_LT(ours, 10);
}

TEST(HomographyRansac, RefusesDegeneratePointSets) {
  const HomographyRansacOptions options;
  std::vector<cv::Point2f> line, moved;
  for (int i = 0; i < 50; ++i) {
    line.emplace_back(10.0f * static_cast<float>(i), 5.0f * static_cast<float>(i));
    moved.emplace_back(10.0f * static_cast<float>(i) + 3.0f, 5.0f * static_cast<float>(i) + 1.0f);
  }
  EXPECT_EQ(HomographyInliers(line, moved, options), 0) << "every sample collinear";
  const std::vector<cv::Point2f> three(line.begin(), line.begin() + 3);
  EXPECT_EQ(HomographyInliers(three, three, options), 0) << "fewer than 4 correspondences";
  const Correspondences c = Make(kPerspective, 40, 0, 5u, 3.0);
  EXPECT_EQ(HomographyInliers(c.from, std::span(c.to).first(30), options), 0) << "sizes differ";
  const std::vector<cv::Point2f> same_point(20, cv::Point2f(100, 100));
  EXPECT_EQ(HomographyInliers(same_point, same_point, options), 0) << "one point repeated";
}

TEST(HomographyRansac, TheSamePointsGiveTheSameCount) {
  const Correspondences c = Make(kPerspective, 40, 120, 9u, 3.0);
  HomographyRansacOptions options;
  const int first = HomographyInliers(c.from, c.to, options);
  EXPECT_EQ(HomographyInliers(c.from, c.to, options), first);
  options.seed = 12345;
  EXPECT_NEAR(HomographyInliers(c.from, c.to, options), first, 3) << "another seed, another sample order";
}

// On the correspondences step 5 really makes (castle-P30 views 1 to 4
// apart, and Herz-Jesus-P25 against castle), the count is at least
// OpenCV's less RANSAC's own spread (more is allowed: on a scene that is no
// plane, either may stop at a smaller consensus than the best), and both put
// each pair on the same side of the inlier floor.
TEST(HomographyRansac, CountsWhatOpenCvCountsOnRealMatches) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<std::string> castle = testing::StrechaImages("strecha-768/castle-P30");
  const std::vector<std::string> herz = testing::StrechaImages("strecha-768/Herz-Jesus-P25");
  ASSERT_GE(castle.size(), 6u);
  ASSERT_FALSE(herz.empty());
  Pipeline pipeline(PipelineOptions{});
  std::vector<SceneDescription> views;
  for (const std::string& path : {castle[0], castle[1], castle[2], castle[3], castle[4], herz[0]}) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(path));
    ASSERT_TRUE(scene.ok()) << path;
    views.push_back(std::move(*scene));
  }
  const PlaceDatabaseOptions defaults;
  for (std::size_t c = 0; c < views.size(); ++c) {
    const QueryFrame frame = QueryFrameOf(views[c]);
    const FrameMatcher matcher(frame, defaults.frame_matching, defaults.frame_cells);
    const double threshold =
        defaults.geometry.ransac_threshold * std::max(views[c].image_size.width, views[c].image_size.height);
    for (std::size_t m = 0; m < views.size(); ++m) {
      if (m == c) continue;
      const FrameMatch match = matcher.Match(ToStoredScene(views[m], RobotId{"r1"}, 0.0).objects);
      if (match.points_query.size() < 4) continue;
      HomographyRansacOptions options;
      options.threshold_px = threshold;
      const int ours = HomographyInliers(match.points_query, match.points_other, options);
      const int opencv = OpenCvInliers(match.points_query, match.points_other, threshold);
      SCOPED_TRACE("view " + std::to_string(c) + " against " + std::to_string(m));
      std::printf("view %zu against %zu: %zu correspondences, ours %d, cv::findHomography %d\n", c, m,
                  match.points_query.size(), ours, opencv);
      EXPECT_GE(ours, opencv - std::max(3, opencv / 10)) << "ours " << ours << ", OpenCV " << opencv;
      EXPECT_EQ(ours >= defaults.geometry.min_inliers, opencv >= defaults.geometry.min_inliers)
          << "ours " << ours << ", OpenCV " << opencv;
    }
  }
}

}  // namespace
}  // namespace placerec
