#include "tests/test_frames.h"

#include <cmath>

#include <opencv2/imgcodecs.hpp>

namespace placerec::testing {
namespace {

std::string ContentName(FrameContent content) {
  return content == FrameContent::kSolid ? "solid" : content == FrameContent::kNoise ? "noise" : "texture";
}

cv::Mat Texture(cv::Size size) {
  cv::Mat image(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const double wave = 60.0 * std::sin(x / 17.0) * std::cos(y / 23.0);
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(x * 200.0 / size.width),
                                            cv::saturate_cast<std::uint8_t>(y * 200.0 / size.height),
                                            cv::saturate_cast<std::uint8_t>(120.0 + wave));
    }
  }
  cv::Mat noise(size, CV_8UC3);
  cv::RNG rng(23);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(16));
  return image + noise;
}

}  // namespace

SyntheticFrame MakeFrame(cv::Size size, FrameContent content, const std::string& ext, bool progressive) {
  cv::Mat image = content == FrameContent::kTexture ? Texture(size) : cv::Mat(size, CV_8UC3, cv::Scalar(160, 120, 80));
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
  const cv::Size full_cost(2898, 2898);  // 8.398 Mpx: ImageLimits::max_full_decode_pixels
  std::vector<SyntheticFrame> frames;
  frames.push_back(MakeFrame(wide, FrameContent::kSolid, ".jpg"));
  frames.push_back(MakeFrame(wide, FrameContent::kNoise, ".jpg"));
  frames.push_back(MakeFrame(square, FrameContent::kNoise, ".jpg"));
  frames.push_back(MakeFrame(full_cost, FrameContent::kNoise, ".jpg", true));
  frames.push_back(MakeFrame(full_cost, FrameContent::kSolid, ".png"));
  return frames;
}

}  // namespace placerec::testing
