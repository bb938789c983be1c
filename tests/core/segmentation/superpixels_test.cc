// Superpixels: our Felzenszwalb-Huttenlocher matches OpenCV ximgproc's on the
// shared photos; every method gives compact labels covering the image.
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/image_decode.h"
#include "core/segmentation/superpixels.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

// Rand index on sampled pixel pairs: how often the two labelings agree on
// whether a pair is in one segment.
double RandIndex(const cv::Mat& a, const cv::Mat& b) {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> pixel(0, static_cast<int>(a.total()) - 1);
  const int pairs = 100000;
  int agree = 0;
  for (int i = 0; i < pairs; ++i) {
    const int p = pixel(rng);
    const int q = pixel(rng);
    agree += (a.at<int>(p) == a.at<int>(q)) == (b.at<int>(p) == b.at<int>(q));
  }
  return static_cast<double>(agree) / pairs;
}

cv::Mat WorkingImage(const std::string& path) {
  Result<cv::Mat> image = DecodeImage(testing::ReadFileBytes(path), ImageLimits{});
  EXPECT_TRUE(image.ok()) << path;
  cv::Mat working;
  if (image.ok()) cv::resize(*image, working, cv::Size(384, 256), 0, 0, cv::INTER_AREA);
  return working;
}

void ExpectCompactLabels(const SuperpixelSegmentation& s, cv::Size size) {
  ASSERT_EQ(s.labels.size(), size);
  ASSERT_EQ(s.labels.type(), CV_32S);
  std::set<int> used;
  for (int y = 0; y < s.labels.rows; ++y) {
    for (int x = 0; x < s.labels.cols; ++x) used.insert(s.labels.at<int>(y, x));
  }
  EXPECT_EQ(static_cast<int>(used.size()), s.count);
  EXPECT_EQ(*used.begin(), 0);
  EXPECT_EQ(*used.rbegin(), s.count - 1);
}

TEST(Superpixels, OurFelzenszwalbMatchesOpenCvOnStrechaPhotos) {
  PLACEREC_REQUIRE_DATA();
  SuperpixelOptions ours;
  SuperpixelOptions opencv;
  opencv.method = SuperpixelMethod::kFelzenszwalbOpenCv;
  std::unique_ptr<SuperpixelSegmenter> a = MakeSuperpixelSegmenter(ours);
  std::unique_ptr<SuperpixelSegmenter> b = MakeSuperpixelSegmenter(opencv);
  int images = 0;
  for (const char* set : {"castle-P30", "Herz-Jesus-P25", "fountain-P11"}) {
    const std::vector<std::string> paths = testing::StrechaImages(std::string("strecha-768/") + set);
    ASSERT_FALSE(paths.empty()) << set;
    for (std::size_t i = 0; i < paths.size(); i += 5) {
      const cv::Mat working = WorkingImage(paths[i]);
      Result<SuperpixelSegmentation> sa = a->Segment(working);
      Result<SuperpixelSegmentation> sb = b->Segment(working);
      ASSERT_TRUE(sa.ok() && sb.ok());
      ExpectCompactLabels(*sa, working.size());
      EXPECT_GE(RandIndex(sa->labels, sb->labels), 0.96) << paths[i];
      EXPECT_NEAR(sa->count, sb->count, 0.15 * sb->count) << paths[i];
      ++images;
    }
  }
  EXPECT_GE(images, 10);
}

// A 6x4 grid of blocks in random colours.
cv::Mat ColourBlocks() {
  cv::Mat image(128, 192, CV_8UC3);
  cv::RNG rng(3);
  for (int by = 0; by < 4; ++by) {
    for (int bx = 0; bx < 6; ++bx) {
      image(cv::Rect(bx * 32, by * 32, 32, 32))
          .setTo(cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)));
    }
  }
  return image;
}

TEST(Superpixels, EveryMethodLabelsEveryPixel) {
  const cv::Mat image = ColourBlocks();
  for (SuperpixelMethod method : {SuperpixelMethod::kFelzenszwalb, SuperpixelMethod::kFelzenszwalbOpenCv,
                                  SuperpixelMethod::kSlic}) {
    SuperpixelOptions options;
    options.method = method;
    Result<SuperpixelSegmentation> s = MakeSuperpixelSegmenter(options)->Segment(image);
    ASSERT_TRUE(s.ok());
    EXPECT_GE(s->count, 12);
    ExpectCompactLabels(*s, image.size());
  }
}

TEST(Superpixels, LargerKGivesFewerSegments) {
  cv::Mat image(128, 192, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(image, image, cv::Size(0, 0), 2.0);
  SuperpixelOptions fine;
  fine.fh_k = 100.0f;
  SuperpixelOptions coarse;
  coarse.fh_k = 2000.0f;
  const int n_fine = MakeSuperpixelSegmenter(fine)->Segment(image)->count;
  const int n_coarse = MakeSuperpixelSegmenter(coarse)->Segment(image)->count;
  EXPECT_GT(n_fine, n_coarse);
}

TEST(Superpixels, OptionsValidate) {
  EXPECT_TRUE(SuperpixelOptions{}.Validate().ok());
  SuperpixelOptions bad;
  bad.fh_k = 0.0f;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
  bad = SuperpixelOptions{};
  bad.fh_min_size = 0;
  EXPECT_EQ(bad.Validate().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace placerec
