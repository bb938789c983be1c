// Steps 3 and 4 of Section III.C: the index objects (objects of c that
// re-observe objects of the robot's recent frames), their landmarks, and
// the range-tree search whose landmarks vote for candidate scenes; and the
// recall ledger's explanation of a scene that got no vote.
#include <algorithm>

#include "core/places/place_database.h"

namespace placerec {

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
    const StoredObject* founder = LandmarkObject(id);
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

std::vector<std::vector<LandmarkMatch>> PlaceDatabase::FindLandmarks(
    const std::vector<const StoredObject*>& objects) const {
  return landmarks_.FindAll(objects, options_.matching,
                            [this](const std::vector<const cv::Mat*>& descriptors) { arena_.ReadAhead(descriptors); });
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
  std::vector<std::size_t> probing;
  std::vector<const StoredObject*> probes;
  for (std::size_t i = 0; i < c.objects.size(); ++i) {
    if (!decision.index_object[i] && !options_.probe_with_all_objects) continue;
    probing.push_back(i);
    probes.push_back(&c.objects[i]);
  }
  const std::vector<std::vector<LandmarkMatch>> found = FindLandmarks(probes);
  for (std::size_t k = 0; k < probing.size(); ++k) {
    const std::size_t i = probing[k];
    const bool index_object = decision.index_object[i];
    const std::vector<LandmarkMatch>& matches = found[k];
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
      const StoredObject* founder = LandmarkObject(id);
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

}  // namespace placerec
