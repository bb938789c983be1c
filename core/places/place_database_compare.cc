// Step 5 of Section III.C: each candidate scene compared with the current
// frame (object counts, matched fraction, time gap, the geometric check
// beyond the paper), and the temporal support of the robot's previous
// frames' loops.
#include <algorithm>

#include <opencv2/calib3d.hpp>

#include "core/places/homography_ransac.h"
#include "core/places/place_database.h"

namespace placerec {
namespace {

// The loop's own score: its inliers as a share of m's stored descriptors.
double InlierShare(int inliers, const StoredScene& m) {
  return static_cast<double>(inliers) / std::max(StoredDescriptorCount(m), 1);
}

// The loop's own score raised by its temporal support (TemporalOptions::Combination).
double SupportedScore(double own, double support, const TemporalOptions& t) {
  const double raised = t.combination == TemporalOptions::Combination::kScaled ? own * (1.0 + t.gain * support)
                                                                               : own + t.carry * support;
  return std::min(1.0, raised);
}

}  // namespace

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

bool MeetsInlierFloor(const Loop& loop, const GeometricCheckOptions& options) {
  return loop.inliers >= options.min_inliers;
}

// Step 5 for one candidate: "if |O_c| is close to |O_m| and around 50% of
// O_c get matched with O_m and there is a big difference between t_c and
// t_m, then detect a loop". m's stored objects are matched with every
// descriptor of the current frame (core/places/frame_matcher.h), so "matched" is
// counted from m's side: the share of O_m re-found in c. The loop's score
// is its own here; CompareCandidates raises it by the temporal support.
std::optional<Loop> PlaceDatabase::CompareScenes(const FrameMatcher& matcher_c, const StoredScene& c,
                                                 const StoredScene& m, TraceStage& refused_at) const {
  refused_at = TraceStage::kCountRatio;
  if (!CountsClose(c, m)) return std::nullopt;
  FrameMatch match = matcher_c.Match(m.objects);
  const double matched = static_cast<double>(match.other_objects_refound) / static_cast<double>(m.objects.size());
  refused_at = TraceStage::kMatchedFraction;
  if (matched < options_.min_matched_fraction) return std::nullopt;
  Loop loop{m.id, m.robot, m.capture_time, matched, std::move(match.pairs), -1};
  if (options_.geometry.enabled) {
    refused_at = TraceStage::kGeometry;
    const int inliers = GeometricInliers(match, c.image_size, options_.geometry);
    if (inliers < std::min(options_.geometry.min_inliers, options_.temporal.min_support_inliers)) return std::nullopt;
    loop.inliers = inliers;
    loop.score = InlierShare(inliers, m);
  }
  return loop;
}

bool PlaceDatabase::CountsClose(const StoredScene& c, const StoredScene& m) const {
  const double nc = static_cast<double>(c.objects.size());
  const double nm = static_cast<double>(m.objects.size());
  return nc > 0 && nm > 0 && std::min(nc, nm) / std::max(nc, nm) >= options_.min_object_count_ratio;
}

bool PlaceDatabase::FarEnoughInTime(const StoredScene& c, const StoredScene& m) const {
  return c.robot != m.robot || std::abs(c.capture_time - m.capture_time) >= options_.min_time_gap_s;
}

// The best loop (reported or hypothesis) of each of the robot's last
// temporal.history frames, its score discounted by carry once per frame
// between (SupportedScore then scales or adds it, TemporalOptions::Combination).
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
// scene m' it closed on, in capture order, each with the previous loops it
// lies next to: the temporal candidates and their support's sources.
PlaceDatabase::SupportSources PlaceDatabase::TemporalSupport(const std::vector<Loop>& previous) const {
  SupportSources sources;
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
      double& best = sources[it->second][p.scene];
      best = std::max(best, p.score);
    }
  }
  return sources;
}

// m's support: the best score of a previous loop it lies next to, with
// require_continuity only of one onto a scene that c's own comparison
// confirmed (`confirmed`: the scenes c closed a loop or hypothesis on).
double PlaceDatabase::SupportOf(const SupportSources& sources, SceneId m, const std::set<SceneId>& confirmed) const {
  const auto it = sources.find(m);
  if (it == sources.end()) return 0.0;
  double best = 0.0;
  for (const auto& [source, score] : it->second) {
    if (!options_.temporal.require_continuity || confirmed.count(source) != 0) best = std::max(best, score);
  }
  return best;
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
  const SupportSources sources = TemporalSupport(previous);
  for (const auto& entry : sources) {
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
  // Every candidate's descriptors asked for before the first is read, and
  // while c's cells are built (DescriptorArena::ReadAhead).
  std::vector<const cv::Mat*> descriptors;
  for (const auto& entry : ranked) {
    const StoredScene& m = scenes_.at(entry.second).scene;
    if (!CountsClose(c, m)) continue;
    for (const StoredObject& o : m.objects) descriptors.push_back(&o.descriptors);
  }
  arena_.ReadAhead(descriptors);
  const FrameMatcher matcher_c(frame, options_.frame_matching, options_.frame_cells);  // c's descriptors prepared once for every candidate
  std::vector<Loop> found;
  for (const auto& [n, scene] : ranked) {
    ++stats.compared;
    TraceStage refused_at = TraceStage::kReported;
    std::optional<Loop> loop = CompareScenes(matcher_c, c, scenes_.at(scene).scene, refused_at);
    if (outcomes != nullptr) (*outcomes)[scene] = refused_at;
    if (loop) found.push_back(std::move(*loop));
  }
  std::set<SceneId> confirmed;
  for (const Loop& loop : found) confirmed.insert(loop.scene);
  for (Loop& loop : found) {
    if (options_.geometry.enabled) {
      loop.score = SupportedScore(loop.score, SupportOf(sources, loop.scene, confirmed), options_.temporal);
    }
    const bool reported = !options_.geometry.enabled ||
                          (loop.score >= options_.geometry.min_score && MeetsInlierFloor(loop, options_.geometry));
    if (outcomes != nullptr && reported) (*outcomes)[loop.scene] = TraceStage::kReported;
    (reported ? compared.loops : compared.hypotheses).push_back(std::move(loop));
  }
  std::stable_sort(compared.loops.begin(), compared.loops.end(),
                   [](const Loop& a, const Loop& b) { return a.score > b.score; });
  return compared;
}

}  // namespace placerec
