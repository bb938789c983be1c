// The whole pipeline on the shared photos and on bad input.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/segmentation/pipeline.h"
#include "tests/test_data.h"

namespace placerec {
namespace {

std::vector<std::string> AllStrechaImages() {
  std::vector<std::string> all;
  for (const char* set : {"castle-P30", "Herz-Jesus-P25", "fountain-P11"}) {
    for (std::string& p : testing::StrechaImages(std::string("strecha-768/") + set)) all.push_back(std::move(p));
  }
  return all;
}

TEST(PipelineOnPhotos, EveryStrechaImageSegmentsAndYieldsSalientObjects) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<std::string> paths = AllStrechaImages();
  ASSERT_EQ(paths.size(), 66u);
  Pipeline pipeline(PipelineOptions{});
  long sift_total = 0, sift_kept = 0;
  for (const std::string& path : paths) {
    Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(path));
    ASSERT_TRUE(scene.ok()) << path << ": " << scene.status().ToString();
    EXPECT_EQ(scene->image_size, cv::Size(768, 512));
    EXPECT_GT(scene->sift_total, 500) << path;
    EXPECT_GT(scene->superpixel_count, 50) << path;
    EXPECT_FALSE(scene->salient_objects.empty()) << path;
    int kept = 0;
    for (const SalientObject& o : scene->salient_objects) {
      EXPECT_EQ(static_cast<int>(o.keypoints.size()), o.descriptors.rows);
      EXPECT_EQ(o.descriptors.cols, 128);
      EXPECT_GE(static_cast<int>(o.keypoints.size()), pipeline.options().saliency.min_sift);
      EXPECT_FALSE(o.contour.empty());
      for (const cv::KeyPoint& kp : o.keypoints) {
        EXPECT_TRUE(o.bbox.contains(cv::Point(static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y))))
            << path << ": keypoint outside its object's box";
      }
      kept += static_cast<int>(o.keypoints.size());
    }
    EXPECT_EQ(kept, scene->sift_kept);
    sift_total += scene->sift_total;
    sift_kept += scene->sift_kept;
  }
  // The paper keeps about 30% (Table 1); the issue asks for 20-40%.
  const double kept_fraction = static_cast<double>(sift_kept) / sift_total;
  EXPECT_GE(kept_fraction, 0.20);
  EXPECT_LE(kept_fraction, 0.40);
}

void ExpectSameScene(const SceneDescription& a, const SceneDescription& b) {
  EXPECT_EQ(a.sift_total, b.sift_total);
  EXPECT_EQ(a.sift_kept, b.sift_kept);
  EXPECT_EQ(a.superpixel_count, b.superpixel_count);
  EXPECT_EQ(a.region_of, b.region_of);
  ASSERT_EQ(a.salient_objects.size(), b.salient_objects.size());
  for (std::size_t i = 0; i < a.salient_objects.size(); ++i) {
    EXPECT_EQ(a.salient_objects[i].bbox, b.salient_objects[i].bbox);
    EXPECT_EQ(a.salient_objects[i].keypoints.size(), b.salient_objects[i].keypoints.size());
    EXPECT_EQ(cv::norm(a.salient_objects[i].descriptors, b.salient_objects[i].descriptors, cv::NORM_INF), 0.0);
  }
}

TEST(PipelineOnPhotos, SameImageTwiceGivesAnIdenticalResult) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<std::string> paths = AllStrechaImages();
  ASSERT_FALSE(paths.empty());
  Pipeline first(PipelineOptions{});
  Pipeline second(PipelineOptions{});
  for (std::size_t i = 0; i < paths.size(); i += 11) {
    const std::vector<std::uint8_t> bytes = testing::ReadFileBytes(paths[i]);
    Result<SceneDescription> a = first.DescribeEncoded(bytes);
    Result<SceneDescription> b = first.DescribeEncoded(bytes);   // same instance, reused buffers
    Result<SceneDescription> c = second.DescribeEncoded(bytes);  // a fresh instance
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    ExpectSameScene(*a, *b);
    ExpectSameScene(*a, *c);
  }
}

TEST(PipelineOnPhotos, PixelLatticeModeAlsoYieldsSalientObjects) {
  PLACEREC_REQUIRE_DATA();
  PipelineOptions options;
  options.random_walk.mode = RandomWalkGraphMode::kPixelLattice;
  Pipeline pipeline(options);
  const std::vector<std::string> paths = testing::StrechaImages("strecha-768/castle-P30");
  ASSERT_FALSE(paths.empty());
  Result<SceneDescription> scene = pipeline.DescribeEncoded(testing::ReadFileBytes(paths[5]));
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  EXPECT_FALSE(scene->salient_objects.empty());
  EXPECT_GT(scene->jigsaw.tests, 0);
}

// Bad input: a clear InvalidArgument, no crash, no giant allocation.
class PipelineBadInput : public ::testing::Test {
 protected:
  Status Describe(const std::vector<std::uint8_t>& bytes) {
    return pipeline_.DescribeEncoded(bytes).status();
  }
  Pipeline pipeline_{PipelineOptions{}};
};

std::vector<std::uint8_t> Encode(const cv::Mat& image, const std::string& ext) {
  std::vector<std::uint8_t> bytes;
  cv::imencode(ext, image, bytes);
  return bytes;
}

TEST_F(PipelineBadInput, EmptyBytes) {
  const Status s = Describe({});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(s.message().empty());
}

TEST_F(PipelineBadInput, TruncatedJpeg) {
  cv::Mat image(256, 256, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  std::vector<std::uint8_t> bytes = Encode(image, ".jpg");
  bytes.resize(bytes.size() / 2);
  EXPECT_EQ(Describe(bytes).code(), StatusCode::kInvalidArgument);
}

TEST_F(PipelineBadInput, Text) {
  const std::string text = "this is not an image, it is a sentence\n";
  EXPECT_EQ(Describe(std::vector<std::uint8_t>(text.begin(), text.end())).code(),
            StatusCode::kInvalidArgument);
}

TEST_F(PipelineBadInput, OneByOneImage) {
  const Status s = Describe(Encode(cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)), ".png"));
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
}

TEST_F(PipelineBadInput, PngHeaderDeclaringHugeDimensions) {
  // A real 64x64 PNG whose IHDR is rewritten to claim 100000x100000: refused
  // from the header, before any decoder allocates 30 GB.
  std::vector<std::uint8_t> bytes = Encode(cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(128)), ".png");
  const std::uint8_t huge[4] = {0x00, 0x01, 0x86, 0xA0};  // 100000, big-endian
  std::memcpy(&bytes[16], huge, 4);
  std::memcpy(&bytes[20], huge, 4);
  const Status s = Describe(bytes);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("100000"), std::string::npos) << s.message();
}

TEST_F(PipelineBadInput, DecodedImagesOfOddShapesDoNotCrash) {
  for (const cv::Size size : {cv::Size(16, 16), cv::Size(4000, 16), cv::Size(16, 3000), cv::Size(17, 33)}) {
    cv::Mat image(size, CV_8UC3);
    cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
    Result<SceneDescription> scene = pipeline_.Describe(image);
    EXPECT_TRUE(scene.ok()) << size << ": " << scene.status().ToString();
  }
  for (const cv::Mat& flat : {cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(0)),
                              cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(255))}) {
    Result<SceneDescription> scene = pipeline_.Describe(flat);
    ASSERT_TRUE(scene.ok()) << scene.status().ToString();
    EXPECT_TRUE(scene->salient_objects.empty());
  }
  EXPECT_EQ(pipeline_.Describe(cv::Mat(8, 8, CV_8UC3)).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pipeline_.Describe(cv::Mat(64, 64, CV_8UC1)).status().code(), StatusCode::kInvalidArgument);
}

// The per-frame cost bound: a frame above max_analysis_side is described at it.
// (3000x1200 is 3.6 Mpx: the side binds, 1024x409 = 0.42 Mpx.)
TEST_F(PipelineBadInput, LargeFramesAreDescribedAtTheAnalysisSide) {
  cv::Mat noise(1200, 3000, CV_8UC3);  // 10.8 MB as PNG, under the 16 MB limit
  cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(255));
  for (const std::string ext : {".jpg", ".png"}) {
    cv::Mat analysed;
    Result<SceneDescription> scene = pipeline_.DescribeEncoded(Encode(noise, ext), &analysed);
    ASSERT_TRUE(scene.ok()) << ext << ": " << scene.status().ToString();
    EXPECT_EQ(scene->image_size, cv::Size(1024, 409)) << ext;
    EXPECT_EQ(analysed.size(), scene->image_size) << ext;
    for (const cv::KeyPoint& k : scene->keypoints) {
      ASSERT_TRUE(k.pt.x < 1024 && k.pt.y < 409) << ext << ": keypoint " << k.pt << " outside the analysed frame";
    }
  }
  Result<SceneDescription> direct = pipeline_.Describe(noise);
  ASSERT_TRUE(direct.ok()) << direct.status().ToString();
  EXPECT_EQ(direct->image_size, cv::Size(1024, 409));
}

TEST(PipelineOptionsTest, MaxAnalysisSideBelowTheSiftDetectionSideIsRefused) {
  PipelineOptions options;
  options.max_analysis_side = 479;
  EXPECT_EQ(options.Validate().code(), StatusCode::kInvalidArgument);
  options.max_analysis_side = 480;
  EXPECT_TRUE(options.Validate().ok());
  options.max_analysis_pixels = 4095;
  EXPECT_EQ(options.Validate().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace placerec
