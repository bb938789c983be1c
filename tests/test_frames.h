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

// kTexture: gradients and waves under mild noise, what a PNG of a photo
// costs to inflate (literals and short matches: the slowest PNG a pixel).
enum class FrameContent { kSolid, kNoise, kTexture };

struct SyntheticFrame {
  std::string name;                 // e.g. "jpeg-noise-8192x2929"
  cv::Size size;                    // declared width x height
  std::vector<std::uint8_t> bytes;  // the encoded frame
};

// One frame: a solid mid-grey-blue, uniform colour noise, or texture (fixed seeds).
// ext is ".jpg" or ".png"; JPEG at quality 50, baseline or progressive (a
// progressive JPEG makes libjpeg hold every DCT coefficient of the frame
// even when it decodes at a reduced scale).
SyntheticFrame MakeFrame(cv::Size size, FrameContent content, const std::string& ext, bool progressive = false);

// The largest frames the default limits accept: JPEG solid and noise at
// 8192x2929, baseline noise at 4898x4898 (24 Mpx); progressive noise and
// PNG solid at 2898x2898, the 8.4 Mpx of max_full_decode_pixels (a noise PNG
// that large is 25 MB, over the 16 MB byte limit). Every one is under 16 MB.
std::vector<SyntheticFrame> MaxSizeFrames();

}  // namespace placerec::testing
