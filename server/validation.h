// Request checks of every RPC, before any decoding or work: what the
// server refuses and why. Each returns InvalidArgument with a message that
// names the field.
//
// Thread-safe (pure functions).
#pragma once

#include <cstdint>
#include <string_view>

#include "core/image_decode.h"
#include "core/status.h"
#include "placerec/v1/placerec.pb.h"

namespace placerec::server {

struct RequestLimits {
  ImageLimits image;                    // bytes, magic, declared dimensions
  double max_future_skew_s = 86400.0;   // capture time at most this far ahead of now
};

// 1-64 characters of [A-Za-z0-9._-].
Status ValidateRobotId(std::string_view robot_id);

// The image bytes: present, within size, JPEG or PNG by magic bytes, and
// declared dimensions within the limits (read from the header, no decoding).
Status ValidateImage(std::string_view image, const ImageLimits& limits);

// robot id, capture time (present, >= 0, not too far ahead of now_us),
// frame id length, image.
Status ValidateSubmit(const v1::SubmitImageRequest& request, const RequestLimits& limits, std::int64_t now_us);

Status ValidateQuery(const v1::QueryPlaceRequest& request, const RequestLimits& limits);

// The extractor's request: the image, and a thumbnail side of 0 (none) or 16-4096.
Status ValidateDescribe(const v1::DescribeRequest& request, const ImageLimits& limits);

// robot filter, time bounds, page size; the page token is checked by ParsePageToken.
Status ValidateListLoops(const v1::ListLoopsRequest& request);

// An empty token is the first page (after id 0); otherwise the decimal loop
// id the previous page ended at.
Result<std::int64_t> ParsePageToken(std::string_view token);

Status ValidateWatchLoops(const v1::WatchLoopsRequest& request);
Status ValidateGetScene(const v1::GetSceneRequest& request);
// A robot, a capture time range (until after from), or both: never every scene.
Status ValidateForgetScenes(const v1::ForgetScenesRequest& request);

}  // namespace placerec::server
