#include "storage/retention.h"

#include <cmath>
#include <utility>

#include <spdlog/spdlog.h>

namespace placerec {
namespace {

Status ValidateSelection(const SceneSelection& selection) {
  if (selection.robot && selection.robot->value.empty()) return InvalidArgumentError("the robot name is empty");
  if (std::isnan(selection.from) || std::isnan(selection.until)) {
    return InvalidArgumentError("the time range is not a number");
  }
  if (!(selection.from < selection.until)) {
    return InvalidArgumentError("the time range is empty: from must be earlier than until");
  }
  if (!selection.robot && std::isinf(selection.from) && std::isinf(selection.until)) {
    return InvalidArgumentError("the selection names every scene: give a robot, a time range or both");
  }
  return Status::Ok();
}

}  // namespace

Result<ScenesDeleted> SceneRetention::RemoveAndDelete(std::vector<SceneId> ids) {
  database_.Remove(ids);
  return store_.DeleteScenes(std::move(ids));
}

Result<ScenesDeleted> SceneRetention::Enforce() {
  std::unique_lock running(running_, std::try_to_lock);
  if (!running.owns_lock()) return ScenesDeleted{};
  std::vector<SceneId> victims = database_.SelectEvictions();
  if (victims.empty()) return ScenesDeleted{};
  Result<ScenesDeleted> deleted = RemoveAndDelete(std::move(victims));
  if (!deleted.ok()) {
    spdlog::warn("retention: evicted scenes stay stored until the next start: {}", deleted.status().ToString());
    return deleted;
  }
  std::lock_guard lock(counts_mutex_);
  counts_.evicted_scenes += static_cast<std::int64_t>(deleted->scenes.size());
  counts_.deleted_loops += static_cast<std::int64_t>(deleted->loops.size());
  ++counts_.evictions;
  return deleted;
}

Result<ScenesDeleted> SceneRetention::Forget(const SceneSelection& selection) {
  if (Status s = ValidateSelection(selection); !s.ok()) return s;
  std::lock_guard running(running_);
  Result<std::vector<SceneId>> ids = store_.SelectScenes(selection);
  if (!ids.ok()) return ids.status();
  if (ids->empty()) return ScenesDeleted{};
  Result<ScenesDeleted> deleted = RemoveAndDelete(std::move(*ids));
  if (!deleted.ok()) return deleted;
  spdlog::info("forget: {} scenes and {} loops deleted", deleted->scenes.size(), deleted->loops.size());
  std::lock_guard lock(counts_mutex_);
  counts_.forgotten_scenes += static_cast<std::int64_t>(deleted->scenes.size());
  counts_.deleted_loops += static_cast<std::int64_t>(deleted->loops.size());
  return deleted;
}

SceneRetention::Counts SceneRetention::counts() const {
  std::lock_guard lock(counts_mutex_);
  return counts_;
}

}  // namespace placerec
