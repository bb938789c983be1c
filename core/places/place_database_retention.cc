// Forgetting (Remove) and retention (RetentionOptions): what leaves the
// database when an operator forgets scenes or a limit is passed, and which
// scenes a limit evicts.
#include <algorithm>
#include <mutex>

#include "core/places/place_database.h"

namespace placerec {
namespace {

// What a landmark costs beside its scene's bytes: its entry, a tree entry
// with its sketch, the slot map's node (LandmarkIndex::memory_bytes counts
// them exactly but walks every landmark).
constexpr std::size_t kLandmarkBytes = 256;
constexpr std::size_t kIndexObjectBytes = 48;  // a landmark_of_ node

// Below `limit` by the slack, once it is passed.
std::size_t Target(std::size_t limit, double slack) {
  return limit - static_cast<std::size_t>(static_cast<double>(limit) * slack);
}

}  // namespace

Status RetentionOptions::Validate() const {
  if (pool < 1) return InvalidArgumentError("retention pool must be >= 1");
  if (!(slack >= 0.0 && slack < 0.5)) return InvalidArgumentError("retention slack must be in [0, 0.5)");
  if (!(loop_protection_s >= 0.0)) return InvalidArgumentError("retention loop_protection_s must be >= 0");
  return Status::Ok();
}

std::size_t PlaceDatabase::SceneBytes(const StoredScene& scene) {
  std::size_t bytes = sizeof(SceneEntry) + 64;
  for (const StoredObject& o : scene.objects) {
    bytes += o.descriptors.total() + o.keypoints.size() * sizeof(cv::Point2f) + sizeof(StoredObject);
  }
  return bytes;
}

std::size_t PlaceDatabase::memory_bytes() const {
  std::shared_lock lock(mutex_);
  return MemoryBytesLocked();
}

std::size_t PlaceDatabase::MemoryBytesLocked() const {
  return scene_bytes_ + landmarks_.size() * kLandmarkBytes + landmark_of_.size() * kIndexObjectBytes;
}

const StoredObject* PlaceDatabase::LandmarkObject(const LandmarkId& id) const {
  if (const StoredObject* representative = landmarks_.Representative(id)) return representative;
  return FindObject(id);
}

void PlaceDatabase::Matched(SceneId id, double time, bool by_loop) {
  const auto it = scenes_.find(id);
  if (it == scenes_.end()) return;
  SceneEntry& entry = it->second;
  if (by_loop) entry.last_loop = std::max(entry.last_loop, time);
  if (time <= entry.last_matched) return;
  by_last_matched_.erase({entry.last_matched, id});
  entry.last_matched = time;
  by_last_matched_.emplace(time, id);
}

// The frame (stored as `query`, or rehearsed into it) and the scenes it
// closed loops onto are matched now.
void PlaceDatabase::NoteLoops(const Decision& decision, SceneId query) {
  const double t = decision.scene.capture_time;
  newest_capture_time_ = std::max(newest_capture_time_, t);
  for (const Loop& loop : decision.loops) Matched(loop.scene, t, /*by_loop=*/true);
  if (!decision.loops.empty()) Matched(query, t, /*by_loop=*/true);
}

// The share of the scene's landmark memberships whose landmark no other
// staying scene belongs to: what evicting it would take from the index. 0
// for a scene no landmark holds (no vote can ever reach it in step 4).
double PlaceDatabase::Uniqueness(const SceneEntry& entry, const std::set<SceneId>& leaving) const {
  int memberships = 0;
  int unique = 0;
  for (std::size_t i = 0; i < entry.scene.objects.size(); ++i) {
    const auto landmark = landmark_of_.find(ObjectKey{entry.scene.id, static_cast<int>(i)});
    if (landmark == landmark_of_.end()) continue;
    ++memberships;
    const std::vector<ObjectKey>& members = landmarks_.MembersOf(landmark->second);
    const bool elsewhere = std::any_of(members.begin(), members.end(), [&](const ObjectKey& m) {
      return m.scene != entry.scene.id && leaving.count(m.scene) == 0;
    });
    unique += !elsewhere;
  }
  return memberships == 0 ? 0.0 : static_cast<double>(unique) / memberships;
}

bool PlaceDatabase::Evictable(const SceneEntry& entry, bool spare_recent_loops) const {
  if (spare_recent_loops && entry.last_loop >= newest_capture_time_ - options_.retention.loop_protection_s) {
    return false;
  }
  const auto robot = robots_.find(entry.scene.robot.value);
  if (robot == robots_.end()) return true;
  const std::deque<SceneId>& recent = robot->second.recent;
  return std::find(recent.begin(), recent.end(), entry.scene.id) == recent.end();
}

std::vector<SceneId> PlaceDatabase::SelectEvictions() const {
  const RetentionOptions& limits = options_.retention;
  std::vector<SceneId> victims;
  if (!limits.enabled()) return victims;
  std::shared_lock lock(mutex_);
  std::size_t scenes = scenes_.size();
  std::size_t bytes = MemoryBytesLocked();
  if (!((limits.max_scenes > 0 && scenes > limits.max_scenes) ||
        (limits.max_index_bytes > 0 && bytes > limits.max_index_bytes))) {
    return victims;
  }
  const std::size_t scene_target = Target(limits.max_scenes, limits.slack);
  const std::size_t byte_target = Target(limits.max_index_bytes, limits.slack);
  const auto over = [&] {
    return (limits.max_scenes > 0 && scenes > scene_target) || (limits.max_index_bytes > 0 && bytes > byte_target);
  };
  // Loop protection first; when it leaves too little to evict (a fleet
  // whose every place closed a loop within the hour), the limit wins: the
  // protected scenes go too, by the same order. A robot's recent scenes never go.
  std::set<SceneId> chosen;
  for (const bool spare_recent_loops : {true, false}) {
    std::vector<const SceneEntry*> pool;  // the least recently matched evictable scenes, in that order
    auto next = by_last_matched_.begin();
    while (over()) {
      for (; next != by_last_matched_.end() && pool.size() < static_cast<std::size_t>(limits.pool); ++next) {
        const SceneEntry& entry = scenes_.at(next->second);
        if (chosen.count(entry.scene.id) == 0 && Evictable(entry, spare_recent_loops)) pool.push_back(&entry);
      }
      if (pool.empty()) break;
      // The lightest, then the least unique, then the least recently matched.
      std::vector<double> unique(pool.size(), 0.0);
      if (limits.prefer_redundant) {
        for (std::size_t k = 0; k < pool.size(); ++k) unique[k] = Uniqueness(*pool[k], chosen);
      }
      std::size_t best = 0;
      for (std::size_t k = 1; k < pool.size(); ++k) {
        const int weight = pool[k]->scene.weight;
        const int best_weight = pool[best]->scene.weight;
        if (weight < best_weight || (weight == best_weight && unique[k] < unique[best])) best = k;
      }
      const auto lightest = pool.begin() + static_cast<std::ptrdiff_t>(best);
      const SceneEntry& victim = **lightest;
      pool.erase(lightest);
      chosen.insert(victim.scene.id);
      victims.push_back(victim.scene.id);
      --scenes;
      bytes -= std::min(bytes, victim.bytes);
    }
  }
  return victims;
}

// The robot's record of a removed scene: its place among the recent
// frames, its capture times (its own and those rehearsed into it), the
// previous loops that closed on it.
void PlaceDatabase::ForgetInRobot(const StoredScene& scene, Removal& removal) {
  const auto it = robots_.find(scene.robot.value);
  if (it == robots_.end()) return;
  RobotState& robot = it->second;
  std::erase(robot.recent, scene.id);
  auto at = robot.by_capture_time.lower_bound(scene.capture_time);
  const auto end = robot.by_capture_time.upper_bound(std::max(scene.capture_time, scene.last_seen));
  while (at != end) {
    if (at->second != scene.id) {
      ++at;
      continue;
    }
    if (at->first != scene.capture_time) ++removal.rehearsals_removed;
    at = robot.by_capture_time.erase(at);
  }
  for (std::optional<Loop>& best : robot.recent_best) {
    if (best && best->scene == scene.id) best.reset();
  }
  if (robot.by_capture_time.empty()) robots_.erase(it);
}

Removal PlaceDatabase::Remove(std::span<const SceneId> ids) {
  Removal removal;
  std::unique_lock lock(mutex_);
  for (const SceneId id : ids) {
    if (scenes_.count(id) != 0) removal.scenes.push_back(id);
  }
  std::sort(removal.scenes.begin(), removal.scenes.end());
  removal.scenes.erase(std::unique(removal.scenes.begin(), removal.scenes.end()), removal.scenes.end());
  const std::size_t landmarks_before = landmarks_.size();
  // Members first, while every removed scene's objects are still there to
  // stand in for a landmark a moment (a removed founder's successor may be
  // removed in the same call).
  const LandmarkIndex::ObjectLookup object_of = [this](const ObjectKey& key) { return FindObject(key); };
  for (const SceneId id : removal.scenes) {
    const StoredScene& scene = scenes_.at(id).scene;
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      const auto landmark = landmark_of_.find(ObjectKey{id, static_cast<int>(i)});
      if (landmark == landmark_of_.end()) continue;
      landmarks_.RemoveMember(landmark->second, landmark->first, object_of);
      landmark_of_.erase(landmark);
    }
  }
  removal.landmarks_removed = landmarks_before - landmarks_.size();
  for (const SceneId id : removal.scenes) {
    const auto it = scenes_.find(id);
    SceneEntry& entry = it->second;
    ForgetInRobot(entry.scene, removal);
    for (const StoredObject& o : entry.scene.objects) arena_.Release(o.descriptors);
    by_last_matched_.erase({entry.last_matched, id});
    scene_bytes_ -= entry.bytes;
    scenes_.erase(it);
  }
  rehearsals_ -= std::min(rehearsals_, removal.rehearsals_removed);
  removed_scenes_ += removal.scenes.size();
  return removal;
}

}  // namespace placerec
