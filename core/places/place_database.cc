// The place database's state and its life cycle: options, the stored form
// of a scene, Decide (which runs the steps of place_database_index.cc and
// place_database_compare.cc), Apply, the rebuild, and the reads. Rehearsal
// is in place_database_rehearsal.cc.
#include "core/places/place_database.h"

#include <algorithm>
#include <cmath>
#include <mutex>

namespace placerec {
namespace {

StoredObject ToStoredObject(const SalientObject& object) {
  StoredObject stored;
  stored.bbox = object.bbox;
  stored.area = object.area;
  stored.saliency = object.saliency;
  stored.keypoints.reserve(object.keypoints.size());
  for (const cv::KeyPoint& kp : object.keypoints) stored.keypoints.push_back(kp.pt);
  // OpenCV's SIFT descriptors are integers in 0..255 held as floats.
  object.descriptors.convertTo(stored.descriptors, CV_8U);
  return stored;
}

}  // namespace

int StoredDescriptorCount(const StoredScene& m) {
  int n = 0;
  for (const StoredObject& o : m.objects) n += o.descriptors.rows;
  return n;
}

const char* TraceStageName(TraceStage stage) {
  switch (stage) {
    case TraceStage::kNoObjects: return "no salient object";
    case TraceStage::kNotRefound: return "objects not re-found";
    case TraceStage::kNotIndexed: return "not in the range tree";
    case TraceStage::kOutsideWindow: return "outside the SIFT-count window";
    case TraceStage::kSketchFiltered: return "dropped by the sketch filter";
    case TraceStage::kOtherLandmark: return "another landmark matched better";
    case TraceStage::kTimeGap: return "step 5: time gap";
    case TraceStage::kCutByMaxCandidates: return "cut by max_candidates";
    case TraceStage::kCountRatio: return "step 5: object count ratio";
    case TraceStage::kMatchedFraction: return "step 5: matched fraction";
    case TraceStage::kGeometry: return "geometric check or score";
    case TraceStage::kReported: return "reported";
  }
  return "unknown";
}

Status PlaceDatabaseOptions::Validate() const {
  if (Status s = matching.Validate(); !s.ok()) return s;
  if (Status s = frame_matching.Validate(); !s.ok()) return s;
  if (Status s = index.Validate(); !s.ok()) return s;
  if (Status s = frame_cells.Validate(); !s.ok()) return s;
  if (recent_frames < 1) return InvalidArgumentError("recent_frames must be >= 1");
  if (min_object_count_ratio < 0.0 || min_object_count_ratio > 1.0) {
    return InvalidArgumentError("min_object_count_ratio must be in [0, 1]");
  }
  if (min_matched_fraction <= 0.0 || min_matched_fraction > 1.0) {
    return InvalidArgumentError("min_matched_fraction must be in (0, 1]");
  }
  if (!(min_time_gap_s >= 0.0)) return InvalidArgumentError("min_time_gap_s must be >= 0");
  if (max_candidates < 1) return InvalidArgumentError("max_candidates must be >= 1");
  if (geometry.min_inliers < 4) return InvalidArgumentError("geometry min_inliers must be >= 4 (a homography)");
  if (arena.chunk_bytes < (std::size_t{1} << 20)) return InvalidArgumentError("arena chunk_bytes must be >= 1 MB");
  if (!(geometry.min_score >= 0.0 && geometry.min_score <= 1.0)) {
    return InvalidArgumentError("geometry min_score must be in [0, 1]");
  }
  if (temporal.window < 0) return InvalidArgumentError("temporal window must be >= 0");
  if (temporal.history < 1) return InvalidArgumentError("temporal history must be >= 1");
  if (temporal.min_support_inliers < 4) return InvalidArgumentError("temporal min_support_inliers must be >= 4");
  if (!(temporal.carry >= 0.0 && temporal.carry < 1.0)) return InvalidArgumentError("temporal carry must be in [0, 1)");
  if (!(temporal.gain >= 0.0 && temporal.gain <= 100.0)) return InvalidArgumentError("temporal gain must be in [0, 100]");
  if (!(geometry.ransac_threshold > 0.0 && geometry.ransac_threshold < 0.1)) {
    return InvalidArgumentError("geometry ransac_threshold must be in (0, 0.1)");
  }
  if (rehearsal.recent < 1 || rehearsal.recent > recent_frames) {
    return InvalidArgumentError("rehearsal recent must be in [1, recent_frames]");
  }
  if (!(rehearsal.min_overlap > 0.0 && rehearsal.min_overlap <= 1.0)) {
    return InvalidArgumentError("rehearsal min_overlap must be in (0, 1]");
  }
  if (Status s = retention.Validate(); !s.ok()) return s;
  return Status::Ok();
}

StoredScene ToStoredScene(const SceneDescription& scene, const RobotId& robot, double capture_time) {
  StoredScene stored;
  stored.robot = robot;
  stored.capture_time = capture_time;
  stored.last_seen = capture_time;
  stored.image_size = scene.image_size;
  stored.sift_total = scene.sift_total;
  stored.objects.reserve(scene.salient_objects.size());
  for (const SalientObject& o : scene.salient_objects) stored.objects.push_back(ToStoredObject(o));
  return stored;
}

PlaceDatabase::PlaceDatabase(const PlaceDatabaseOptions& options)
    : options_(options), arena_(options.arena), landmarks_(options.index) {}

PlaceDatabase::~PlaceDatabase() = default;

const StoredObject* PlaceDatabase::FindObject(const ObjectKey& key) const {
  const auto it = scenes_.find(key.scene);
  if (it == scenes_.end() || key.index < 0 ||
      key.index >= static_cast<int>(it->second.scene.objects.size())) {
    return nullptr;
  }
  return &it->second.scene.objects[static_cast<std::size_t>(key.index)];
}

bool PlaceDatabase::IsIndexObject(const ObjectKey& key) const {
  const auto it = scenes_.find(key.scene);
  return it != scenes_.end() && it->second.index_object[static_cast<std::size_t>(key.index)];
}

Result<Decision> PlaceDatabase::Decide(const SceneDescription& scene, const RobotId& robot,
                                       double capture_time, DecisionTrace* trace) {
  if (robot.value.empty()) return InvalidArgumentError("robot id is empty");
  if (!std::isfinite(capture_time)) return InvalidArgumentError("capture time is not a finite number");
  Decision decision;
  decision.scene = ToStoredScene(scene, robot, capture_time);
  decision.scene.id = SceneId{next_scene_id_.fetch_add(1)};
  std::shared_lock lock(mutex_);
  std::vector<std::vector<ObjectKey>> partners;
  SelectIndexObjects(decision, partners);
  const std::map<SceneId, int> votes = CandidateScenes(decision, partners);
  Outcomes outcomes;
  Compared compared = CompareCandidates(decision.scene, QueryFrameOf(scene), votes, PreviousLoops(robot),
                                        /*apply_time_gap=*/true, /*extra_candidates=*/0, decision.stats,
                                        trace != nullptr ? &outcomes : nullptr);
  decision.loops = std::move(compared.loops);
  decision.hypotheses = std::move(compared.hypotheses);
  if (trace != nullptr) FillTrace(decision, outcomes, *trace);
  if (decision.rehearsal) DropWhatARehearsalDoesNotKeep(decision);
  return decision;
}

void PlaceDatabase::Apply(const Decision& decision) {
  if (decision.rehearsal) {
    Rehearse(decision);
  } else {
    Insert(decision, decision.scene);
  }
}

void PlaceDatabase::Restore(Decision&& decision) {
  if (decision.rehearsal) {
    Rehearse(decision);
    return;
  }
  StoredScene scene = std::move(decision.scene);
  Insert(decision, std::move(scene));
}

void PlaceDatabase::PrepareRestore(Decision& decision) {
  for (StoredObject& o : decision.scene.objects) {
    if (!arena_.Holds(o.descriptors)) o.descriptors = arena_.Copy(o.descriptors);
  }
}

void PlaceDatabase::AdoptDescriptorMemory(ExternalDescriptorMemory memory) { arena_.Adopt(std::move(memory)); }

// `scene` is the decision's scene, taken apart from it so that Restore can
// move it in.
void PlaceDatabase::Insert(const Decision& decision, StoredScene scene) {
  for (StoredObject& o : scene.objects) {
    if (!arena_.Holds(o.descriptors)) o.descriptors = arena_.Copy(o.descriptors);
  }
  std::unique_lock lock(mutex_);
  SceneEntry& entry = scenes_[scene.id];
  entry.scene = std::move(scene);
  const StoredScene& c = entry.scene;
  entry.index_object = decision.index_object;
  entry.last_matched = std::max(c.capture_time, c.last_seen);  // a restored scene's rehearsals count
  entry.bytes = SceneBytes(c);
  scene_bytes_ += entry.bytes;
  by_last_matched_.emplace(entry.last_matched, c.id);
  for (const ObjectKey& key : decision.promoted) {
    const auto it = scenes_.find(key.scene);
    if (it != scenes_.end()) it->second.index_object[static_cast<std::size_t>(key.index)] = true;
  }
  // Founders first, so that joining a landmark founded in this same
  // decision works. An object whose scene was removed after the decision
  // was taken is skipped (Remove), as storage skips it.
  for (const auto& [object, landmark] : decision.landmark_of) {
    if (object != landmark) continue;
    const StoredObject* o = FindObject(object);
    if (o == nullptr) continue;
    landmarks_.Insert(landmark, *o);
    landmark_of_[object] = landmark;
  }
  for (const auto& [object, landmark] : decision.landmark_of) {
    if (object == landmark) continue;
    const StoredObject* o = FindObject(object);
    if (o == nullptr) continue;
    landmarks_.AddMember(landmark, object, *o);
    landmark_of_[object] = landmark;
  }
  NoteLoops(decision, c.id);
  RobotState& robot = robots_[c.robot.value];
  robot.by_capture_time.emplace(c.capture_time, c.id);
  RememberBestLoop(decision, robot);
  std::deque<SceneId>& recent = robot.recent;
  recent.push_back(c.id);
  while (static_cast<int>(recent.size()) > options_.recent_frames) recent.pop_front();
  std::int64_t next = next_scene_id_.load();
  while (next <= c.id.value && !next_scene_id_.compare_exchange_weak(next, c.id.value + 1)) {
  }
}

Result<std::vector<Loop>> PlaceDatabase::Query(const SceneDescription& scene, int max_results) const {
  if (max_results < 1) return InvalidArgumentError("max_results must be >= 1");
  StoredScene c = ToStoredScene(scene, RobotId{}, 0.0);
  std::shared_lock lock(mutex_);
  std::vector<const StoredObject*> probes;
  for (const StoredObject& object : c.objects) probes.push_back(&object);
  std::map<SceneId, int> votes;
  for (const std::vector<LandmarkMatch>& matches : FindLandmarks(probes)) {
    std::set<SceneId> seen;
    ScenesOfMatches(matches, seen);
    for (const SceneId s : seen) ++votes[s];
  }
  DecisionStats stats;
  // A query ranks, it does not decide: every candidate that passes the
  // geometric check, whatever its score, and max_results more candidates
  // compared than a decision would (with no time gap, the query's own
  // neighbours in time take candidate slots).
  Compared compared =
      CompareCandidates(c, QueryFrameOf(scene), votes, {}, /*apply_time_gap=*/false, max_results, stats);
  std::vector<Loop> loops = std::move(compared.loops);
  loops.insert(loops.end(), compared.hypotheses.begin(), compared.hypotheses.end());
  std::stable_sort(loops.begin(), loops.end(), [](const Loop& a, const Loop& b) { return a.score > b.score; });
  if (loops.size() > static_cast<std::size_t>(max_results)) loops.resize(static_cast<std::size_t>(max_results));
  return loops;
}

std::optional<StoredScene> PlaceDatabase::GetScene(SceneId id) const {
  std::shared_lock lock(mutex_);
  const auto it = scenes_.find(id);
  if (it == scenes_.end()) return std::nullopt;
  StoredScene copy = it->second.scene;
  for (StoredObject& o : copy.objects) o.descriptors = o.descriptors.clone();  // off the arena
  return copy;
}

std::optional<double> PlaceDatabase::LastCaptureTime(const RobotId& robot) const {
  std::shared_lock lock(mutex_);
  const auto it = robots_.find(robot.value);
  if (it == robots_.end() || it->second.by_capture_time.empty()) return std::nullopt;
  return it->second.by_capture_time.rbegin()->first;  // capture times increase: the latest applied
}

std::optional<SceneId> PlaceDatabase::FindScene(const RobotId& robot, double capture_time) const {
  std::shared_lock lock(mutex_);
  const auto it = robots_.find(robot.value);
  if (it == robots_.end()) return std::nullopt;
  const auto scene = it->second.by_capture_time.find(capture_time);
  if (scene == it->second.by_capture_time.end()) return std::nullopt;
  return scene->second;
}

PlaceDatabaseStats PlaceDatabase::stats() const {
  std::shared_lock lock(mutex_);
  PlaceDatabaseStats s;
  s.scenes = scenes_.size();
  s.robots = robots_.size();
  s.landmarks = landmarks_.size();
  s.rehearsals = rehearsals_;
  s.removed_scenes = removed_scenes_;
  for (const auto& [id, entry] : scenes_) {
    s.objects += entry.scene.objects.size();
    for (const StoredObject& o : entry.scene.objects) s.descriptors += static_cast<std::size_t>(o.descriptors.rows);
  }
  lock.unlock();
  s.memory_bytes = memory_bytes();
  return s;
}

}  // namespace placerec
