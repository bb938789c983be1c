// Frames made at test time for the per-frame cost bound (issue 17): the
// largest the default ImageLimits accept (8192 px sides, 24 Mpx), solid
// colour or noise, as JPEG or PNG, and a 640x480 frame to compare with.
//
//   for (const SyntheticFrame& f : MaxSizeFrames()) Submit(f.bytes);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace placerec::testing {

enum class FrameContent { kSolid, kNoise };

struct SyntheticFrame {
  std::string name;                 // e.g. "jpeg-noise-8192x2929"
  cv::Size size;                    // declared width x height
  std::vector<std::uint8_t> bytes;  // the encoded frame
};

// One frame: a solid mid-grey-blue, or uniform colour noise (fixed seed).
// ext is ".jpg" or ".png"; JPEG at quality 50, baseline or progressive (a
// progressive JPEG makes libjpeg hold every DCT coefficient of the frame
// even when it decodes at a reduced scale).
SyntheticFrame MakeFrame(cv::Size size, FrameContent content, const std::string& ext, bool progressive = false);

// The largest frames the default limits accept: JPEG solid and noise at
// 8192x2929, noise at 4898x4898 baseline and progressive, PNG solid at
// 4898x4898 (a noise PNG of 24 Mpx is 72 MB, over the 16 MB byte limit).
// Every one is under 16 MB.
std::vector<SyntheticFrame> MaxSizeFrames();

}  // namespace placerec::testing
