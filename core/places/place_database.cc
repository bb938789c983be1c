#include "core/places/place_database.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <set>

#include <opencv2/calib3d.hpp>

#include "core/places/homography_ransac.h"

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

int StoredDescriptors(const StoredScene& m) {
  int n = 0;
  for (const StoredObject& o : m.objects) n += o.descriptors.rows;
  return n;
}

// The loop's own score: its inliers as a share of m's stored descriptors.
double InlierShare(int inliers, const StoredScene& m) {
  return static_cast<double>(inliers) / std::max(StoredDescriptors(m), 1);
}

}  // namespace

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
  if (!(geometry.ransac_threshold > 0.0 && geometry.ransac_threshold < 0.1)) {
    return InvalidArgumentError("geometry ransac_threshold must be in (0, 0.1)");
  }
  if (rehearsal.recent < 1 || rehearsal.recent > recent_frames) {
    return InvalidArgumentError("rehearsal recent must be in [1, recent_frames]");
  }
  if (!(rehearsal.min_overlap > 0.0 && rehearsal.min_overlap <= 1.0)) {
    return InvalidArgumentError("rehearsal min_overlap must be in (0, 1]");
  }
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

// Section III.B: the objects of c that the robot saw in its recent frames
// are index objects, and so are the earlier objects they re-observe.
void PlaceDatabase::SelectIndexObjects(Decision& decision,
                                       std::vector<std::vector<ObjectKey>>& partners) const {
  const StoredScene& c = decision.scene;
  decision.index_object.assign(c.objects.size(), false);
  partners.assign(c.objects.size(), {});
  const auto robot = robots_.find(c.robot.value);
  if (robot == robots_.end()) return;  // a robot's first frame: nothing to re-observe yet
  std::set<ObjectKey> promoted;
  const SceneMatcher matcher(c.objects, options_.matching);  // c's descriptors stacked once for all recent frames
  const std::deque<SceneId>& recent = robot->second.recent;
  for (std::size_t i = 0; i < recent.size(); ++i) {
    const SceneId earlier_id = recent[i];
    const StoredScene& earlier = scenes_.at(earlier_id).scene;
    const SceneMatch match = matcher.Match(earlier.objects);
    if (options_.rehearsal.enabled && recent.size() - i <= static_cast<std::size_t>(options_.rehearsal.recent)) {
      ConsiderRehearsal(decision, earlier, static_cast<int>(match.points_query.size()));
    }
    for (const ObjectPair& pair : match.pairs) {
      const ObjectKey key{earlier_id, pair.other};
      decision.index_object[static_cast<std::size_t>(pair.query)] = true;
      partners[static_cast<std::size_t>(pair.query)].push_back(key);
      if (!IsIndexObject(key)) promoted.insert(key);
    }
  }
  decision.promoted.assign(promoted.begin(), promoted.end());
}

namespace {

// A rehearsed frame changes nothing in the index, reports no loop onto the
// scene it stayed at, and keeps no object pair (its objects are not stored).
void DropWhatARehearsalDoesNotKeep(Decision& decision) {
  const SceneId into = decision.rehearsal->into;
  decision.index_object.assign(decision.scene.objects.size(), false);
  decision.promoted.clear();
  decision.landmark_of.clear();
  for (std::vector<Loop>* loops : {&decision.loops, &decision.hypotheses}) {
    std::erase_if(*loops, [&](const Loop& loop) { return loop.scene == into; });
    for (Loop& loop : *loops) loop.pairs.clear();
  }
}

}  // namespace

// Rehearsal: the frame overlaps `earlier` (one of its robot's newest scenes)
// by `correspondences`; it becomes the rehearsal target when that is the
// largest overlap so far and at least min_overlap.
void PlaceDatabase::ConsiderRehearsal(Decision& decision, const StoredScene& earlier, int correspondences) const {
  const int larger = std::max(StoredDescriptors(decision.scene), StoredDescriptors(earlier));
  if (larger == 0) return;
  const double overlap = static_cast<double>(correspondences) / larger;
  if (overlap < options_.rehearsal.min_overlap) return;
  if (!decision.rehearsal || overlap > decision.rehearsal->overlap) {
    decision.rehearsal = Decision::Rehearsal{earlier.id, overlap};
  }
}

// The landmark a new index object belongs to: the best of the range tree's
// match and the landmarks of the objects it re-observes (found now or
// earlier), by correspondences; none when nothing passes the thresholds.
std::optional<LandmarkId> PlaceDatabase::LandmarkFor(
    const StoredObject& object, const std::vector<LandmarkMatch>& matches, const std::vector<ObjectKey>& partners,
    const std::map<ObjectKey, LandmarkId>& pending) const {
  std::optional<LandmarkMatch> best;
  if (!matches.empty()) best = matches.front();
  for (const ObjectKey& partner : partners) {
    const auto p = pending.find(partner);
    const auto known = landmark_of_.find(partner);
    const LandmarkId id = p != pending.end() ? p->second : known != landmark_of_.end() ? known->second : partner;
    if (best && best->id == id) continue;
    const StoredObject* founder = FindObject(id);
    if (founder == nullptr) continue;
    const int n = ObjectCorrespondences(object, *founder, options_.matching);
    if (n > 0 && (!best || n > best->correspondences)) best = LandmarkMatch{id, n};
  }
  if (!best) return std::nullopt;
  return best->id;
}

// The scenes of every landmark an object matches ("output the scene number
// set s of o_m"), into `seen`: each verified landmark that passes, not only
// the best, since a place seen from another side matches its own landmark
// less well than a look-alike (the recall ledger's "another landmark
// matched better": 4 of castle-P30's 14 loop frames with the best alone).
void PlaceDatabase::ScenesOfMatches(const std::vector<LandmarkMatch>& matches, std::set<SceneId>& seen) const {
  for (const LandmarkMatch& match : matches) {
    for (const SceneId s : landmarks_.ScenesOf(match.id)) seen.insert(s);
  }
}

// Step 4: every index object searches the range tree; a match adds the
// landmark's scenes to M, no match founds a new landmark. Returns M as
// scene -> number of c's landmarks seen there.
std::map<SceneId, int> PlaceDatabase::CandidateScenes(
    Decision& decision, const std::vector<std::vector<ObjectKey>>& partners) const {
  std::map<ObjectKey, LandmarkId> pending;  // landmarks founded or joined in this decision
  for (const ObjectKey& key : decision.promoted) {
    const StoredObject* object = FindObject(key);
    const std::optional<LandmarkId> id =
        LandmarkFor(*object, landmarks_.FindAll(*object, options_.matching), {}, pending);
    pending[key] = id.value_or(key);
    decision.landmark_of.emplace_back(key, id.value_or(key));
  }
  std::map<SceneId, int> votes;
  const StoredScene& c = decision.scene;
  for (std::size_t i = 0; i < c.objects.size(); ++i) {
    const bool index_object = decision.index_object[i];
    if (!index_object && !options_.probe_with_all_objects) continue;
    const std::vector<LandmarkMatch> matches = landmarks_.FindAll(c.objects[i], options_.matching);
    std::set<SceneId> seen;
    ScenesOfMatches(matches, seen);
    if (index_object) {
      ++decision.stats.index_objects;
      const ObjectKey key{c.id, static_cast<int>(i)};
      const std::optional<LandmarkId> id = LandmarkFor(c.objects[i], matches, partners[i], pending);
      decision.landmark_of.emplace_back(key, id.value_or(key));
      if (id) {
        ++decision.stats.landmark_matches;
        for (const SceneId s : landmarks_.ScenesOf(*id)) seen.insert(s);
        for (const auto& [object, landmark] : pending) {
          if (landmark == *id) seen.insert(object.scene);
        }
      }
    }
    for (const SceneId s : seen) ++votes[s];
  }
  votes.erase(c.id);
  return votes;
}

int GeometricInliers(const FrameMatch& match, cv::Size image_size, const GeometricCheckOptions& g) {
  const double threshold = g.ransac_threshold * std::max(image_size.width, image_size.height);
  if (static_cast<int>(match.points_query.size()) < g.min_inliers) return 0;
  if (g.model == GeometricCheckOptions::Model::kHomography) {
    HomographyRansacOptions ransac;
    ransac.threshold_px = threshold;
    return HomographyInliers(match.points_query, match.points_other, ransac);
  }
  try {
    cv::Mat mask;
    const cv::Mat model =
        cv::findFundamentalMat(match.points_query, match.points_other, cv::FM_RANSAC, threshold, 0.99, mask);
    // When RANSAC finds no model OpenCV leaves the mask unwritten: count nothing then.
    return model.empty() || mask.empty() ? 0 : cv::countNonZero(mask);
  } catch (const cv::Exception&) {
    return 0;  // degenerate point sets: no geometry to confirm the loop
  }
}

// Step 5 for one candidate: "if |O_c| is close to |O_m| and around 50% of
// O_c get matched with O_m and there is a big difference between t_c and
// t_m, then detect a loop". m's stored objects are matched with every
// descriptor of the current frame (core/frame_matcher.h), so "matched" is
// counted from m's side: the share of O_m re-found in c.
std::optional<Loop> PlaceDatabase::CompareScenes(const FrameMatcher& matcher_c, const StoredScene& c,
                                                 const StoredScene& m, double support,
                                                 TraceStage& refused_at) const {
  const double nc = static_cast<double>(c.objects.size());
  const double nm = static_cast<double>(m.objects.size());
  refused_at = TraceStage::kCountRatio;
  if (nc == 0 || nm == 0 || std::min(nc, nm) / std::max(nc, nm) < options_.min_object_count_ratio) {
    return std::nullopt;
  }
  FrameMatch match = matcher_c.Match(m.objects);
  const double matched = static_cast<double>(match.other_objects_refound) / nm;
  refused_at = TraceStage::kMatchedFraction;
  if (matched < options_.min_matched_fraction) return std::nullopt;
  Loop loop{m.id, m.robot, m.capture_time, matched, std::move(match.pairs), -1};
  if (options_.geometry.enabled) {
    refused_at = TraceStage::kGeometry;
    const int inliers = GeometricInliers(match, c.image_size, options_.geometry);
    if (inliers < std::min(options_.geometry.min_inliers, options_.temporal.min_support_inliers)) return std::nullopt;
    loop.inliers = inliers;
    loop.score = std::min(1.0, InlierShare(inliers, m) + options_.temporal.carry * support);
  }
  return loop;
}

bool PlaceDatabase::FarEnoughInTime(const StoredScene& c, const StoredScene& m) const {
  return c.robot != m.robot || std::abs(c.capture_time - m.capture_time) >= options_.min_time_gap_s;
}

// The best loop (reported or hypothesis) of each of the robot's last
// temporal.history frames, its score discounted by carry once per frame
// between (the previous frame's is discounted once more in CompareScenes).
// One a frame: consecutive frames' best loops lie next to each other, and
// each adds up to 2 window + 1 scenes to compare.
std::vector<Loop> PlaceDatabase::PreviousLoops(const RobotId& robot) const {
  std::vector<Loop> previous;
  const auto it = robots_.find(robot.value);
  if (it == robots_.end() || !options_.temporal.enabled) return previous;
  double discount = 1.0;
  for (const std::optional<Loop>& best : it->second.recent_best) {
    if (best) {
      previous.push_back(*best);
      previous.back().score *= discount;
    }
    discount *= options_.temporal.carry;
  }
  return previous;
}

// The scenes of each previous loop's robot at most `window` scenes from the
// scene it closed on, in capture order, each with the best score of a
// previous loop it lies next to: the temporal candidates and their support.
std::map<SceneId, double> PlaceDatabase::TemporalSupport(const std::vector<Loop>& previous) const {
  std::map<SceneId, double> support;
  for (const Loop& p : previous) {
    const auto robot = robots_.find(p.robot.value);
    if (robot == robots_.end()) continue;
    const std::map<double, SceneId>& order = robot->second.by_capture_time;
    const auto at = order.find(p.capture_time);
    if (at == order.end()) continue;
    auto lo = at;
    for (int k = 0; k < options_.temporal.window && lo != order.begin(); ++k) --lo;
    auto hi = at;
    for (int k = 0; k <= options_.temporal.window && hi != order.end(); ++k) ++hi;
    for (auto it = lo; it != hi; ++it) {
      double& best = support[it->second];
      best = std::max(best, p.score);
    }
  }
  return support;
}

PlaceDatabase::Compared PlaceDatabase::CompareCandidates(const StoredScene& c, const QueryFrame& frame,
                                                         const std::map<SceneId, int>& votes,
                                                         const std::vector<Loop>& previous, bool apply_time_gap,
                                                         int extra_candidates, DecisionStats& stats,
                                                         Outcomes* outcomes) const {
  std::vector<std::pair<int, SceneId>> ranked;
  for (const auto& [scene, n] : votes) {
    const auto it = scenes_.find(scene);
    if (it == scenes_.end()) continue;
    if (apply_time_gap && !FarEnoughInTime(c, it->second.scene)) {
      if (outcomes != nullptr) (*outcomes)[scene] = TraceStage::kTimeGap;
      continue;
    }
    ranked.push_back({n, scene});
  }
  stats.candidates = static_cast<int>(votes.size());
  // Most shared landmarks first; among equals the older scene, whose place
  // has been known longest.
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  const std::size_t limit = static_cast<std::size_t>(options_.max_candidates + extra_candidates);
  if (ranked.size() > limit) {
    if (outcomes != nullptr) {
      for (std::size_t i = limit; i < ranked.size(); ++i) {
        (*outcomes)[ranked[i].second] = TraceStage::kCutByMaxCandidates;
      }
    }
    ranked.resize(limit);
  }
  // The scenes next to the previous frame's loops are compared too, votes or
  // not: the range tree may miss a place the previous frame already found.
  const std::map<SceneId, double> support = TemporalSupport(previous);
  for (const auto& entry : support) {
    const SceneId scene = entry.first;
    const auto it = scenes_.find(scene);
    if (scene == c.id || it == scenes_.end() || (apply_time_gap && !FarEnoughInTime(c, it->second.scene))) continue;
    if (std::none_of(ranked.begin(), ranked.end(), [&](const auto& r) { return r.second == scene; })) {
      ranked.push_back({0, scene});
      if (outcomes != nullptr) outcomes->erase(scene);
    }
  }
  Compared compared;
  if (ranked.empty()) return compared;  // a new place: no cells to build
  const FrameMatcher matcher_c(frame, options_.frame_matching, options_.frame_cells);  // c's descriptors prepared once for every candidate
  for (const auto& [n, scene] : ranked) {
    ++stats.compared;
    TraceStage refused_at = TraceStage::kReported;
    const StoredScene& m = scenes_.at(scene).scene;
    const auto supported = support.find(scene);
    std::optional<Loop> loop =
        CompareScenes(matcher_c, c, m, supported == support.end() ? 0.0 : supported->second, refused_at);
    const bool reported = loop && (!options_.geometry.enabled || (loop->score >= options_.geometry.min_score &&
                                                                   loop->inliers >= options_.geometry.min_inliers));
    if (outcomes != nullptr) (*outcomes)[scene] = reported ? TraceStage::kReported : refused_at;
    if (loop) (reported ? compared.loops : compared.hypotheses).push_back(std::move(*loop));
  }
  std::stable_sort(compared.loops.begin(), compared.loops.end(),
                   [](const Loop& a, const Loop& b) { return a.score > b.score; });
  return compared;
}

// Why m got no vote in step 4: the furthest any of c's probing objects got
// with any landmark that m's objects belong to.
TraceStage PlaceDatabase::WhyNotVoted(const StoredScene& c, const Decision& decision, SceneId m) const {
  const auto it = scenes_.find(m);
  if (c.objects.empty() || it == scenes_.end() || it->second.scene.objects.empty()) return TraceStage::kNoObjects;
  const StoredScene& scene_m = it->second.scene;
  if (MatchSceneObjects(c.objects, scene_m.objects, options_.matching).pairs.empty()) return TraceStage::kNotRefound;
  std::set<LandmarkId> landmarks;
  for (std::size_t i = 0; i < scene_m.objects.size(); ++i) {
    const auto l = landmark_of_.find(ObjectKey{m, static_cast<int>(i)});
    if (l != landmark_of_.end()) landmarks.insert(l->second);
  }
  TraceStage furthest = TraceStage::kNotIndexed;
  for (std::size_t i = 0; i < c.objects.size(); ++i) {
    if (!decision.index_object[i] && !options_.probe_with_all_objects) continue;
    for (const LandmarkId& id : landmarks) {
      const StoredObject* founder = FindObject(id);
      if (founder == nullptr || ObjectCorrespondences(c.objects[i], *founder, options_.matching) == 0) continue;
      const LandmarkIndex::Probe probe = landmarks_.Explain(c.objects[i], id);
      const TraceStage stage = probe == LandmarkIndex::Probe::kShortlisted ? TraceStage::kOtherLandmark
                               : probe == LandmarkIndex::Probe::kFiltered  ? TraceStage::kSketchFiltered
                               : probe == LandmarkIndex::Probe::kOutsideWindow ? TraceStage::kOutsideWindow
                                                                                : TraceStage::kNotIndexed;
      furthest = std::max(furthest, stage);
    }
  }
  return furthest;
}

// Every scene voted for has its outcome from CompareCandidates; the others
// are explained by WhyNotVoted.
void PlaceDatabase::FillTrace(const Decision& decision, const Outcomes& outcomes, DecisionTrace& trace) const {
  trace.stages.clear();
  for (const SceneId m : trace.targets) {
    const auto o = outcomes.find(m);
    trace.stages.push_back(o != outcomes.end() ? o->second : WhyNotVoted(decision.scene, decision, m));
  }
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

void PlaceDatabase::Rehearse(const Decision& decision) {
  const SceneId into = decision.rehearsal->into;
  std::unique_lock lock(mutex_);
  if (const auto it = scenes_.find(into); it != scenes_.end()) {
    StoredScene& scene = it->second.scene;
    ++scene.weight;
    scene.last_seen = std::max(scene.last_seen, decision.scene.capture_time);
  }
  RobotState& robot = robots_[decision.scene.robot.value];
  robot.by_capture_time.emplace(decision.scene.capture_time, into);
  RememberBestLoop(decision, robot);
  ++rehearsals_;
}

void PlaceDatabase::RestoreRehearsal(const RobotId& robot, double capture_time, SceneId into) {
  std::unique_lock lock(mutex_);
  robots_[robot.value].by_capture_time.emplace(capture_time, into);
  ++rehearsals_;
}

// The decision's best loop or hypothesis, for the temporal support of the
// robot's next frames.
void PlaceDatabase::RememberBestLoop(const Decision& decision, RobotState& robot) const {
  std::optional<Loop> best;
  for (const std::vector<Loop>* loops : {&decision.loops, &decision.hypotheses}) {
    for (const Loop& loop : *loops) {
      if (!best || loop.score > best->score) best = loop;
    }
  }
  robot.recent_best.push_front(std::move(best));
  while (static_cast<int>(robot.recent_best.size()) > options_.temporal.history) robot.recent_best.pop_back();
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
  for (const ObjectKey& key : decision.promoted) {
    const auto it = scenes_.find(key.scene);
    if (it != scenes_.end()) it->second.index_object[static_cast<std::size_t>(key.index)] = true;
  }
  // Founders first, so that joining a landmark founded in this same decision works.
  for (const auto& [object, landmark] : decision.landmark_of) {
    if (object != landmark) continue;
    if (const StoredObject* o = FindObject(object)) landmarks_.Insert(landmark, *o, object.scene);
    landmark_of_[object] = landmark;
  }
  for (const auto& [object, landmark] : decision.landmark_of) {
    if (object == landmark) continue;
    landmarks_.AddScene(landmark, object.scene);
    landmark_of_[object] = landmark;
  }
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
  std::map<SceneId, int> votes;
  for (const StoredObject& object : c.objects) {
    std::set<SceneId> seen;
    ScenesOfMatches(landmarks_.FindAll(object, options_.matching), seen);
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
  for (const auto& [id, entry] : scenes_) {
    s.objects += entry.scene.objects.size();
    for (const StoredObject& o : entry.scene.objects) {
      s.descriptors += static_cast<std::size_t>(o.descriptors.rows);
      s.memory_bytes += o.descriptors.total() + o.keypoints.size() * sizeof(cv::Point2f) + sizeof(StoredObject);
    }
    s.memory_bytes += sizeof(SceneEntry) + 64;
  }
  s.memory_bytes += landmarks_.memory_bytes() + landmark_of_.size() * 48;
  return s;
}

}  // namespace placerec
