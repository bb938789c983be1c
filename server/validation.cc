#include "server/validation.h"

#include <charconv>
#include <span>
#include <string>

#include "core/thumbnail.h"

namespace placerec::server {
namespace {

constexpr std::size_t kMaxRobotIdLength = 64;
constexpr std::size_t kMaxFrameIdLength = 128;
constexpr int kMaxQueryResults = 100;
constexpr int kMaxPageSize = 1000;

bool IsRobotIdChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
         c == '-';
}

}  // namespace

Status ValidateRobotId(std::string_view robot_id) {
  if (robot_id.empty()) return InvalidArgumentError("robot_id is missing");
  if (robot_id.size() > kMaxRobotIdLength) {
    return InvalidArgumentError("robot_id is longer than " + std::to_string(kMaxRobotIdLength) + " characters");
  }
  for (const char c : robot_id) {
    if (!IsRobotIdChar(c)) return InvalidArgumentError("robot_id may hold only A-Z a-z 0-9 . _ -");
  }
  return Status::Ok();
}

Status ValidateImage(std::string_view image, const ImageLimits& limits) {
  if (image.empty()) return InvalidArgumentError("image is missing");
  if (image.size() > limits.max_bytes) {
    return InvalidArgumentError("image is " + std::to_string(image.size()) + " bytes, over the limit of " +
                                std::to_string(limits.max_bytes));
  }
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(image.data()), image.size());
  const Result<ImageHeader> header = ReadImageHeader(bytes);
  if (!header.ok()) return InvalidArgumentError("image: " + header.status().message());
  if (Status size = CheckDeclaredSize(*header, limits); !size.ok()) return InvalidArgumentError("image: " + size.message());
  return Status::Ok();
}

Status ValidateSubmit(const v1::SubmitImageRequest& request, const RequestLimits& limits, std::int64_t now_us) {
  if (Status s = ValidateRobotId(request.robot_id()); !s.ok()) return s;
  if (!request.has_capture_time_us()) return InvalidArgumentError("capture_time_us is missing");
  if (request.capture_time_us() < 0) return InvalidArgumentError("capture_time_us is negative");
  const double ahead_s = static_cast<double>(request.capture_time_us() - now_us) * 1e-6;
  if (ahead_s > limits.max_future_skew_s) {
    return InvalidArgumentError("capture_time_us is " + std::to_string(static_cast<long long>(ahead_s)) +
                                " s ahead of the server clock");
  }
  if (request.frame_id().size() > kMaxFrameIdLength) {
    return InvalidArgumentError("frame_id is longer than " + std::to_string(kMaxFrameIdLength) + " bytes");
  }
  return ValidateImage(request.image(), limits.image);
}

Status ValidateDescribe(const v1::DescribeRequest& request, const ImageLimits& limits) {
  if (request.thumbnail_side() != 0) {
    ThumbnailOptions thumbnail;
    thumbnail.max_side = request.thumbnail_side();
    if (Status s = thumbnail.Validate(); !s.ok()) return InvalidArgumentError("thumbnail_side: " + s.message());
  }
  return ValidateImage(request.image(), limits);
}

Status ValidateQuery(const v1::QueryPlaceRequest& request, const RequestLimits& limits) {
  if (request.max_results() < 0 || request.max_results() > kMaxQueryResults) {
    return InvalidArgumentError("max_results must be in [0, " + std::to_string(kMaxQueryResults) + "]");
  }
  return ValidateImage(request.image(), limits.image);
}

Status ValidateListLoops(const v1::ListLoopsRequest& request) {
  if (!request.robot_id().empty()) {
    if (Status s = ValidateRobotId(request.robot_id()); !s.ok()) return s;
  }
  if (request.since_us() < 0 || request.until_us() < 0) return InvalidArgumentError("since_us/until_us are negative");
  if (request.until_us() != 0 && request.until_us() < request.since_us()) {
    return InvalidArgumentError("until_us is before since_us");
  }
  if (request.page_size() < 0 || request.page_size() > kMaxPageSize) {
    return InvalidArgumentError("page_size must be in [0, " + std::to_string(kMaxPageSize) + "]");
  }
  return Status::Ok();
}

Result<std::int64_t> ParsePageToken(std::string_view token) {
  if (token.empty()) return std::int64_t{0};
  std::int64_t id = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), id);
  if (error != std::errc() || end != token.data() + token.size() || id < 0) {
    return InvalidArgumentError("page_token is not one this server gave");
  }
  return id;
}

Status ValidateWatchLoops(const v1::WatchLoopsRequest& request) {
  if (!request.robot_id().empty()) {
    if (Status s = ValidateRobotId(request.robot_id()); !s.ok()) return s;
  }
  if (request.from_loop_id() < 0) return InvalidArgumentError("from_loop_id is negative");
  return Status::Ok();
}

Status ValidateGetScene(const v1::GetSceneRequest& request) {
  if (request.scene_id() <= 0) return InvalidArgumentError("scene_id must be > 0");
  return Status::Ok();
}

Status ValidateForgetScenes(const v1::ForgetScenesRequest& request) {
  if (!request.robot_id().empty()) {
    if (Status s = ValidateRobotId(request.robot_id()); !s.ok()) return s;
  }
  if ((request.has_from_capture_time_us() && request.from_capture_time_us() < 0) ||
      (request.has_until_capture_time_us() && request.until_capture_time_us() < 0)) {
    return InvalidArgumentError("from_capture_time_us/until_capture_time_us are negative");
  }
  if (request.has_from_capture_time_us() && request.has_until_capture_time_us() &&
      request.until_capture_time_us() <= request.from_capture_time_us()) {
    return InvalidArgumentError("until_capture_time_us must be after from_capture_time_us");
  }
  if (request.robot_id().empty() && !request.has_from_capture_time_us() && !request.has_until_capture_time_us()) {
    return InvalidArgumentError("the request names every scene: give a robot_id, a capture time range or both");
  }
  return Status::Ok();
}

}  // namespace placerec::server
