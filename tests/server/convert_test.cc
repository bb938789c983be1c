// An extractor's answer (server/convert.h): a description survives the wire
// as the place database reads it, and the check refuses what breaks it.
#include <gtest/gtest.h>

#include "core/places/frame_matcher.h"
#include "server/convert.h"
#include "server/scene_extractor.h"
#include "tests/server/server_test_support.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

server::Extraction Describe(const std::string& image, const ThumbnailOptions& thumbnail) {
  server::PipelineExtractor extractor{PipelineOptions{}};
  Result<server::Extraction> extraction = extractor.Extract(image, &thumbnail, {});
  EXPECT_TRUE(extraction.ok()) << extraction.status().ToString();
  return extraction.ok() ? std::move(*extraction) : server::Extraction{};
}

bool SameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && (a.empty() || cv::norm(a, b, cv::NORM_INF) == 0.0);
}

TEST(Convert, AnExtractorsAnswerIsTheDescriptionThePlaceDatabaseReads) {
  PLACEREC_REQUIRE_DATA();
  const std::vector<SequenceFrame> frames = LoadSequence("strecha-768/castle-P30");
  ASSERT_FALSE(frames.empty());
  const ThumbnailOptions thumbnail;
  const server::Extraction sent = Describe(FrameRequestOf(frames[0]).image(), thumbnail);
  v1::DescribeResponse wire;
  server::ToProto(sent, &wire);
  const PipelineOptions pipeline;
  const Result<server::Extraction> got = server::FromProto(
      wire, server::DescriptionLimits{pipeline.max_analysis_side, pipeline.max_analysis_pixels, &thumbnail});
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  const SceneDescription& a = sent.scene;
  const SceneDescription& b = got->scene;
  EXPECT_EQ(b.image_size, a.image_size);
  EXPECT_EQ(b.sift_total, a.sift_total);
  EXPECT_EQ(b.sift_kept, a.sift_kept);
  EXPECT_EQ(b.superpixel_count, a.superpixel_count);
  EXPECT_EQ(b.regions.size(), a.regions.size());
  EXPECT_EQ(b.object_of_keypoint, a.object_of_keypoint);
  EXPECT_TRUE(SameMat(b.descriptors, a.descriptors)) << "SIFT's values are integers 0-255: bytes lose nothing";
  ASSERT_EQ(b.salient_objects.size(), a.salient_objects.size());
  for (std::size_t o = 0; o < a.salient_objects.size(); ++o) {
    EXPECT_EQ(b.salient_objects[o].bbox, a.salient_objects[o].bbox);
    EXPECT_EQ(b.salient_objects[o].keypoints.size(), a.salient_objects[o].keypoints.size());
    EXPECT_TRUE(SameMat(b.salient_objects[o].descriptors, a.salient_objects[o].descriptors));
  }
  const QueryFrame qa = QueryFrameOf(a);
  const QueryFrame qb = QueryFrameOf(b);
  EXPECT_EQ(qb.points, qa.points);
  EXPECT_TRUE(SameMat(qb.descriptors, qa.descriptors));
  EXPECT_EQ(got->thumbnail, sent.thumbnail);
}

}  // namespace
}  // namespace placerec::testing
