// Rehearsal (RehearsalOptions): a frame that re-observes one of its
// robot's newest scenes closely strengthens that scene instead of being
// stored.
#include <algorithm>
#include <mutex>

#include "core/places/place_database.h"

namespace placerec {

// Rehearsal: the frame overlaps `earlier` (one of its robot's newest scenes)
// by `correspondences`; it becomes the rehearsal target when that is the
// largest overlap so far and at least min_overlap.
void PlaceDatabase::ConsiderRehearsal(Decision& decision, const StoredScene& earlier, int correspondences) const {
  const int larger = std::max(StoredDescriptorCount(decision.scene), StoredDescriptorCount(earlier));
  if (larger == 0) return;
  const double overlap = static_cast<double>(correspondences) / larger;
  if (overlap < options_.rehearsal.min_overlap) return;
  if (!decision.rehearsal || overlap > decision.rehearsal->overlap) {
    decision.rehearsal = Decision::Rehearsal{earlier.id, overlap};
  }
}

// A rehearsed frame changes nothing in the index, reports no loop onto the
// scene it stayed at, and keeps no object pair (its objects are not stored).
void PlaceDatabase::DropWhatARehearsalDoesNotKeep(Decision& decision) {
  const SceneId into = decision.rehearsal->into;
  decision.index_object.assign(decision.scene.objects.size(), false);
  decision.promoted.clear();
  decision.landmark_of.clear();
  for (std::vector<Loop>* loops : {&decision.loops, &decision.hypotheses}) {
    std::erase_if(*loops, [&](const Loop& loop) { return loop.scene == into; });
    for (Loop& loop : *loops) loop.pairs.clear();
  }
}

void PlaceDatabase::Rehearse(const Decision& decision) {
  const SceneId into = decision.rehearsal->into;
  std::unique_lock lock(mutex_);
  const auto it = scenes_.find(into);
  if (it == scenes_.end()) return;  // removed after the decision was taken: storage refused the rehearsal
  StoredScene& scene = it->second.scene;
  ++scene.weight;
  scene.last_seen = std::max(scene.last_seen, decision.scene.capture_time);
  Matched(into, decision.scene.capture_time, /*by_loop=*/false);
  NoteLoops(decision, into);
  RobotState& robot = robots_[decision.scene.robot.value];
  robot.by_capture_time.emplace(decision.scene.capture_time, into);
  RememberBestLoop(decision, robot);
  ++rehearsals_;
}

void PlaceDatabase::RestoreRehearsal(const RobotId& robot, double capture_time, SceneId into) {
  std::unique_lock lock(mutex_);
  robots_[robot.value].by_capture_time.emplace(capture_time, into);
  newest_capture_time_ = std::max(newest_capture_time_, capture_time);
  ++rehearsals_;
}

}  // namespace placerec
