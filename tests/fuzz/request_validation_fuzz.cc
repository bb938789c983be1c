// The request checks of every RPC (server/validation.h) on any bytes parsed
// as each request message: none may crash, and what passes holds what the
// checks promise.
#include <cstddef>
#include <cstdint>

#include <google/protobuf/stubs/logging.h>

#include "server/validation.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

using placerec::fuzz::Check;
namespace v1 = placerec::v1;

// 2026-01-01 in microseconds: a fixed server clock keeps runs reproducible.
constexpr std::int64_t kNowUs = 1'767'225'600'000'000;

void CheckSubmit(const std::uint8_t* data, std::size_t size, const placerec::server::RequestLimits& limits) {
  v1::SubmitImageRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return;
  if (!placerec::server::ValidateSubmit(request, limits, kNowUs).ok()) return;
  Check(placerec::server::ValidateRobotId(request.robot_id()).ok(), "an accepted submit has a valid robot id");
  Check(request.has_capture_time_us() && request.capture_time_us() >= 0, "an accepted submit has a capture time");
  Check(placerec::server::ValidateImage(request.image(), limits.image).ok(), "an accepted submit has a valid image");
}

void CheckQuery(const std::uint8_t* data, std::size_t size, const placerec::server::RequestLimits& limits) {
  v1::QueryPlaceRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return;
  if (!placerec::server::ValidateQuery(request, limits).ok()) return;
  Check(request.max_results() >= 0 && request.max_results() <= 100, "an accepted query asks for 0-100 results");
  Check(!request.image().empty(), "an accepted query has an image");
}

void CheckListLoops(const std::uint8_t* data, std::size_t size) {
  v1::ListLoopsRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return;
  const placerec::Result<std::int64_t> after = placerec::server::ParsePageToken(request.page_token());
  if (after.ok()) Check(*after >= 0, "a page token is a loop id >= 0");
  if (!placerec::server::ValidateListLoops(request).ok()) return;
  Check(request.page_size() >= 0 && request.page_size() <= 1000, "an accepted page size is 0-1000");
  Check(request.until_us() == 0 || request.until_us() >= request.since_us(), "accepted time bounds are ordered");
}

void CheckOthers(const std::uint8_t* data, std::size_t size) {
  v1::WatchLoopsRequest watch;
  if (watch.ParseFromArray(data, static_cast<int>(size)) && placerec::server::ValidateWatchLoops(watch).ok()) {
    Check(watch.from_loop_id() >= 0, "an accepted watch starts at a loop id >= 0");
  }
  v1::GetSceneRequest scene;
  if (scene.ParseFromArray(data, static_cast<int>(size)) && placerec::server::ValidateGetScene(scene).ok()) {
    Check(scene.scene_id() > 0, "an accepted scene id is > 0");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // protobuf logs every string field that is not UTF-8 (and then refuses the
  // message): at fuzzing rates that would be all the output there is.
  const google::protobuf::LogSilencer quiet;
  const placerec::server::RequestLimits limits;
  CheckSubmit(data, size, limits);
  CheckQuery(data, size, limits);
  CheckListLoops(data, size);
  CheckOthers(data, size);
  return 0;
}
