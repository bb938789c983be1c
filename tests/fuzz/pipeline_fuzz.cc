// The whole pipeline (core/segmentation/pipeline.h Describe) on images of any size within
// 16..256 per side and any content: the first two bytes give the width and
// height, the rest are the BGR pixels (repeated when too few, zero when none).
// Every such image is valid input, so Describe must succeed, and its counts
// must agree with each other.
#include <cstddef>
#include <cstdint>
#include <memory>

#include <opencv2/core.hpp>

#include "core/segmentation/pipeline.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

constexpr int kMinSide = 16;
constexpr int kSideRange = 256 - kMinSide + 1;

cv::Mat ImageOf(const std::uint8_t* data, std::size_t size) {
  const int width = kMinSide + (size > 0 ? data[0] % kSideRange : 0);
  const int height = kMinSide + (size > 1 ? data[1] % kSideRange : 0);
  cv::Mat image(height, width, CV_8UC3, cv::Scalar::all(0));
  const std::size_t pixels_given = size > 2 ? size - 2 : 0;
  if (pixels_given == 0) return image;
  std::uint8_t* out = image.ptr<std::uint8_t>();  // continuous: freshly allocated
  const std::size_t total = image.total() * image.elemSize();
  for (std::size_t i = 0; i < total; ++i) out[i] = data[2 + i % pixels_given];
  return image;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using placerec::fuzz::Check;
  // One pipeline for the whole run, as a server worker keeps one: its reused
  // buffers are part of what is tested.
  static const std::unique_ptr<placerec::Pipeline> pipeline = [] {
    cv::setNumThreads(1);
    return std::make_unique<placerec::Pipeline>(placerec::PipelineOptions{});
  }();
  const cv::Mat image = ImageOf(data, size);
  const placerec::Result<placerec::SceneDescription> scene = pipeline->Describe(image);
  if (!scene.ok()) std::fprintf(stderr, "Describe failed: %s\n", scene.status().ToString().c_str());
  Check(scene.ok(), "Describe succeeds on every 8-bit BGR image of at least 16x16");
  Check(scene->image_size == image.size(), "the scene has the image's size");
  Check(scene->region_of.size() == static_cast<std::size_t>(scene->superpixel_count), "one region per superpixel");
  int kept = 0;
  for (const placerec::SalientObject& object : scene->salient_objects) {
    Check(object.region >= 0 && object.region < static_cast<int>(scene->regions.size()), "object region in range");
    Check(object.descriptors.rows == static_cast<int>(object.keypoints.size()), "one descriptor per keypoint");
    kept += static_cast<int>(object.keypoints.size());
  }
  Check(kept == scene->sift_kept, "sift_kept counts the salient objects' keypoints");
  Check(scene->sift_kept <= scene->sift_total, "kept <= detected");
  return 0;
}
