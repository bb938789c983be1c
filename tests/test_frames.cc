#include "tests/test_frames.h"

#include <opencv2/imgcodecs.hpp>

namespace placerec::testing {
namespace {

std::string ContentName(FrameContent content) { return content == FrameContent::kSolid ? "solid" : "noise"; }

}  // namespace

SyntheticFrame MakeFrame(cv::Size size, FrameContent content, const std::string& ext, bool progressive) {
  cv::Mat image(size, CV_8UC3, cv::Scalar(160, 120, 80));
  if (content == FrameContent::kNoise) {
    cv::RNG rng(17);
    rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  }
  SyntheticFrame frame;
  frame.name = std::string(ext == ".png" ? "png-" : progressive ? "jpeg-progressive-" : "jpeg-") +
               ContentName(content) + "-" + std::to_string(size.width) + "x" + std::to_string(size.height);
  frame.size = size;
  cv::imencode(ext, image, frame.bytes, {cv::IMWRITE_JPEG_QUALITY, 50, cv::IMWRITE_JPEG_PROGRESSIVE, progressive});
  return frame;
}

std::vector<SyntheticFrame> MaxSizeFrames() {
  const cv::Size wide(8192, 2929);    // 8192 px side, 23.99 Mpx
  const cv::Size square(4898, 4898);  // 23.99 Mpx
  std::vector<SyntheticFrame> frames;
  frames.push_back(MakeFrame(wide, FrameContent::kSolid, ".jpg"));
  frames.push_back(MakeFrame(wide, FrameContent::kNoise, ".jpg"));
  frames.push_back(MakeFrame(square, FrameContent::kNoise, ".jpg"));
  frames.push_back(MakeFrame(square, FrameContent::kNoise, ".jpg", true));
  frames.push_back(MakeFrame(square, FrameContent::kSolid, ".png"));
  return frames;
}

}  // namespace placerec::testing
