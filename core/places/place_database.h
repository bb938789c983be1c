// The place database and the loop-closing algorithm of Section III.B-C,
// shared by every robot of the fleet.
//
//   PlaceDatabase db(PlaceDatabaseOptions{});
//   Result<Decision> d = db.Decide(scene_description, RobotId{"alpha"}, t_seconds);
//   ... persist *d (storage/) ...
//   db.Apply(*d);                       // now part of the index
//   if (!d->new_place()) Use(d->loops);
//   Result<std::vector<Loop>> ranked = db.Query(other_description, 5);  // reads only
//
// Deciding and applying are separate so that a server can commit a frame's
// decision to durable storage before the in-memory index changes, and so
// that the index can be rebuilt at start-up by applying the stored decisions
// again in scene order (Restore) with the same result.
//
// Thread-safe: Decide, Query and the accessors may run concurrently with
// each other and with Apply (a reader-writer lock guards the index). A
// robot's own frames must be decided and applied one after another, in
// capture order; different robots may interleave.
#pragma once

#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <shared_mutex>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/place_types.h"
#include "core/places/descriptor_arena.h"
#include "core/places/frame_matcher.h"
#include "core/places/landmark_index.h"
#include "core/places/object_matcher.h"
#include "core/scene.h"
#include "core/status.h"

namespace placerec {

struct GeometricCheckOptions {
  // Beyond the paper; on by default: it removed every false loop that the
  // looser step-5 thresholds below let through on tour (core/README.md).
  bool enabled = true;
  enum class Model { kFundamental, kHomography } model = Model::kHomography;
  // RANSAC inlier distance as a share of the current frame's longer side:
  // 3 px at 768 px. A fixed 3 px is 2% of a 160x120 frame, where chance
  // homographies then gather a dozen inliers (the corridor's false loops).
  double ransac_threshold = 0.004;
  // Fewest RANSAC inliers for a loop to be reported: a floor under the
  // relative score for frames that store few descriptors (the corridor's
  // 160x120 frames store ~90: at 8 one chance loop stood there, at 10 none;
  // castle-P30 and tour lose a true loop frame each at 12).
  int min_inliers = 10;
  // The loop's score is its inliers as a share of m's stored descriptors (a
  // relative measure: a scene that stores 300 descriptors and one that
  // stores 1,500 are judged alike), raised by its temporal support; a loop
  // stands when the score is at least this. Chosen with TemporalOptions'
  // gain on castle-P30 and tour, in their walks and 20 shuffled orders: no
  // false loop of theirs scores above 0.040 on its own evidence, and 0.055
  // loses a true loop frame of each walk (core/README.md).
  double min_score = 0.05;
};

// The geometric check of step 5: the RANSAC inliers of the model through a
// match's correspondences; 0 when there are fewer than min_inliers or no
// model is found. image_size is the current frame's (the inlier distance is
// relative to it).
int GeometricInliers(const FrameMatch& match, cv::Size image_size, const GeometricCheckOptions& options);

// Whether a loop that passed the geometric check has the inliers to be
// reported (min_inliers, the floor under the score); it is reported when its
// score reaches min_score too. A lower min_score reports exactly the
// hypotheses that meet the floor (`placerec eval`'s sweep counts them).
bool MeetsInlierFloor(const Loop& loop, const GeometricCheckOptions& options);

// Beyond the paper: temporal consistency over a robot's consecutive frames,
// as DLoopDetector and RTAB-Map use. A loop of c onto m is supported when
// the robot's previous frame closed a loop onto a scene of m's robot at most
// `window` scenes from m: true revisits come in runs, chance matches alone.
struct TemporalOptions {
  bool enabled = true;
  int window = 2;       // scenes either side of m
  // A loop k frames back gives carry^(k-1) of its score as support; with
  // Combination::kAdded a supported loop's score adds this share of its
  // support (0.7 let chance loops accumulate too: castle-P30 0.93 -> 0.86).
  double carry = 0.5;
  // How the support enters a loop's score. kScaled: its own score times
  // (1 + gain x support), so support strengthens what the frame's own
  // comparison shows and cannot lift a loop with little evidence of its own;
  // kAdded: its own score plus carry x support. kAdded lifted chance loops of
  // 10 inliers (own score 0.02) onto a neighbour of m' to 0.1-0.17 when the
  // frames came in another order (core/README.md "Photos in another order").
  enum class Combination { kScaled, kAdded } combination = Combination::kScaled;
  // kScaled's gain; chosen with min_score in one grid on castle-P30 and tour
  // in 20 shuffled orders and in their walks (core/README.md).
  double gain = 3.0;
  // The robot's last frames whose loops give support, the previous one
  // first; a loop k frames back counts carry^(k-1) of its score, so one
  // frame that missed the place does not break a run.
  int history = 3;
  // Fewest RANSAC inliers for a loop below the reporting thresholds to be
  // kept as support (castle-P30 with 12: 0.86; with 8: 0.93).
  int min_support_inliers = 8;
  // A previous loop onto m' supports the current frame's loops only when the
  // frame's own comparison with m' passes the geometric check: the robot is
  // still where that loop put it. Temporal consistency assumes a walk; photos
  // of unrelated places one after another (`placerec eval --shuffle`) had
  // their false loops lifted by chance neighbours of m' in capture order
  // (core/README.md "Photos in another order").
  bool require_continuity = true;
};

// Step 5's matching of a candidate's stored descriptors with every
// descriptor of the current frame: Lowe's ratio test with a looser distance
// cut than object matching, since the ratio test runs against the whole
// frame here (castle-P30 and tour, recall at 100% precision: 180 -> 0.71 /
// 0.70, 250 -> 0.93 / 0.82; core/README.md).
inline ObjectMatchOptions DefaultFrameMatching() {
  ObjectMatchOptions options;
  options.max_distance = 250.0;
  return options;
}

// Rehearsal (beyond the paper; RTAB-Map's name for it): a frame that
// re-observes one of its robot's newest stored scenes so closely that
// storing it would add nothing (standing still, crawling, a second pass
// seconds later) is answered as usual but not stored: the scene it matched
// is strengthened instead (StoredScene::weight, last_seen). The database
// then grows with the places a robot sees, not with its frames.
struct RehearsalOptions {
  bool enabled = true;
  // The robot's newest stored scenes a frame may be rehearsed into: a
  // robot that stands still or crawls re-observes the scene it stored last.
  int recent = 2;
  // Overlap: the object-match correspondences (the ratio test that selects
  // the index objects) between the frame and the scene, as a share of the
  // larger of the two's stored descriptors. A relative measure, so frames
  // of any texture or resolution are judged alike. Measured: core/README.md
  // "Rehearsal".
  double min_overlap = 0.5;
};

// Retention (beyond the paper): a bound on what the database holds, for a
// service that runs for months. When a limit is passed, SelectEvictions
// names the scenes to forget: among the `pool` scenes matched least
// recently (a scene is matched when it is stored, rehearsed into, or one
// end of a loop), the one of lowest weight (of those, the one whose
// landmarks other scenes hold too), then the next, until the database is
// back within its limits. Never evicted: a robot's newest
// recent_frames scenes (step 3 re-observes them, rehearsal strengthens
// them); spared while others can go: a scene of a loop found within
// loop_protection_s (when every other scene is such a scene, the limit
// wins and they go too, in the same order). Times are
// capture times: the age of a match is measured against the newest frame
// the database has seen, so the choice depends on the frames alone (a
// rebuild chooses alike).
struct RetentionOptions {
  std::size_t max_scenes = 0;       // stored scenes at most; 0: no limit
  std::size_t max_index_bytes = 0;  // PlaceDatabase::memory_bytes() at most; 0: no limit
  // Candidates weighed by weight, least recently matched first: a place
  // seen often outlives one seen once, among the oldest; 1 would be oldest
  // first whatever the weight.
  int pool = 64;
  // Among the lightest of the pool, evict first the scene whose places
  // other scenes hold too (its landmarks have members elsewhere): a path
  // is thinned rather than its oldest stretch cut off (core/README.md
  // "Retention and forgetting": fleet at 40 of 66 scenes keeps recall at
  // 100% precision 0.81, oldest first 0.41; tour 0.89 either way).
  bool prefer_redundant = true;
  // Past a limit, evict down to this share below it, so that evictions come
  // in batches (one storage transaction each) rather than one every frame:
  // 1% of 100,000 scenes is one deletion every 1,000 frames.
  double slack = 0.01;
  double loop_protection_s = 3600.0;  // a loop found within the last hour spares both its scenes while others can go

  bool enabled() const { return max_scenes > 0 || max_index_bytes > 0; }
  Status Validate() const;
};

struct PlaceDatabaseOptions {
  ObjectMatchOptions matching;   // object matching (ratio test): index objects, landmarks
  ObjectMatchOptions frame_matching = DefaultFrameMatching();  // step 5 (core/frame_matcher.h)
  DescriptorCellsOptions frame_cells;  // step 5's nearest neighbours in the current frame (core/places/descriptor_cells.h)
  LandmarkIndexOptions index;    // the range tree of index objects
  // Section III.B: "comparing the set of salient objects obtained in current
  // position with those obtained in previous positions": an object is an
  // index object when it matches an object of one of the same robot's last
  // recent_frames frames; that earlier object becomes one too.
  // 5 (measured against 3 on tour: more index objects, recall 0.37 -> 0.44).
  int recent_frames = 5;
  // Step 5, "|O_c| is close to |O_m|": min(|O_c|, |O_m|) / max(...) at least
  // this (0.5 found no loop on castle-P30: our object counts vary more
  // between views than the paper's).
  double min_object_count_ratio = 0.3;
  // Step 5, "around 50% of O_c get matched with O_m". Our salient objects are
  // less repeatable between views than the paper's (about 20% of the
  // true correspondences have both ends kept), so 50% detects nothing;
  // 0.1 with the geometric check detects most (README "Loop closing").
  double min_matched_fraction = 0.1;
  // Step 5, "a big difference between t_c and t_m", seconds, same robot only:
  // another robot's scene needs no gap.
  double min_time_gap_s = 60.0;
  // Scenes of M compared in step 5, those sharing the most landmarks first;
  // bounds a frame's cost whatever the size of the database.
  // 10: the same recall at 100% precision as 15 and 30 on castle and tour
  // (tour: 25 true loops against 26) for a third of the step-5 work.
  int max_candidates = 10;
  // Step 4 searches the range tree with the index objects IO_c only; with
  // this, the other salient objects of c search it too (without being
  // inserted), so a revisited place is found even when the frame's own
  // index objects were not re-observed (README "Loop closing").
  bool probe_with_all_objects = true;
  GeometricCheckOptions geometry;
  TemporalOptions temporal;
  RehearsalOptions rehearsal;
  RetentionOptions retention;
  DescriptorArenaOptions arena;  // where the stored scenes' descriptors live (huge pages)

  Status Validate() const;
};

// What step 5 compared, for the record and the logs.
struct DecisionStats {
  int index_objects = 0;      // |IO_c|
  int landmark_matches = 0;   // index objects that matched a landmark
  int candidates = 0;         // |M| without c
  int compared = 0;           // candidate scenes compared in step 5
};

// Where steps 4-5 left one stored scene m for the current frame c, in the
// order of the algorithm: what `placerec eval --explain` counts to say at
// which stage a true loop was lost.
enum class TraceStage {
  kNoObjects,           // c or m has no salient object
  kNotRefound,          // no object of c matches an object of m
  kNotIndexed,          // no landmark of m's objects matches an object of c
  kOutsideWindow,       // the landmarks that match lie outside the SIFT-count windows
  kSketchFiltered,      // inside a window, but the sketch filter dropped them
  kOtherLandmark,       // verified, but another landmark (not seen in m) matched better
  kTimeGap,             // voted for, but the same robot's and too recent
  kCutByMaxCandidates,  // voted for, but not among the max_candidates best
  kCountRatio,          // step 5: |O_c| not close to |O_m|
  kMatchedFraction,     // step 5: too small a share of O_m re-found in c
  kGeometry,            // the geometric check refused it, or its score stayed below min_score
  kReported,            // a loop
};
const char* TraceStageName(TraceStage stage);

// Asked of Decide for the scenes in `targets`; it fills one stage per target.
struct DecisionTrace {
  std::vector<SceneId> targets;     // set by the caller
  std::vector<TraceStage> stages;   // filled by Decide, one per target
};

// The decision for one frame: everything Apply needs, and everything a
// durable store must keep to rebuild the same index.
struct Decision {
  StoredScene scene;                           // c, with its new id
  std::vector<bool> index_object;              // per object of c: in IO_c
  std::vector<ObjectKey> promoted;             // earlier objects of the robot that became index objects now
  // Every new index object (of c or promoted) and its landmark: itself when
  // it founds a new one ("insert o_i into the range tree"), else the
  // landmark it matched ("s = s u c").
  std::vector<std::pair<ObjectKey, LandmarkId>> landmark_of;
  std::vector<Loop> loops;                     // best score first; empty for a new place
  // Loops that passed the geometric check with a score below min_score:
  // never reported, they support the robot's next frames (TemporalOptions:
  // a run of weak loops onto one place adds up; castle-P30 and tour with
  // support from reported loops only: 0.79 / 0.82, with these: 0.93 / 0.89).
  // Not stored: after a restart a robot's support starts from its stored loops.
  std::vector<Loop> hypotheses;
  DecisionStats stats;
  // Set when the frame is rehearsed (RehearsalOptions): `scene` is then not
  // stored and changes nothing in the index (no index objects, promotions or
  // landmarks); the scene `into` gains its weight and last-seen time. Its
  // loops are reported (onto `into` itself none: the robot stayed there),
  // without object pairs, since the frame's objects are not kept.
  struct Rehearsal {
    SceneId into;
    double overlap = 0.0;  // as RehearsalOptions::min_overlap measures it
  };
  std::optional<Rehearsal> rehearsal;

  bool new_place() const { return loops.empty(); }
  // The scene that stands for the frame: its own, or the one it was rehearsed into.
  SceneId place() const { return rehearsal ? rehearsal->into : scene.id; }
};

// What the database holds.
struct PlaceDatabaseStats {
  std::size_t scenes = 0;
  std::size_t objects = 0;
  std::size_t descriptors = 0;
  std::size_t landmarks = 0;
  std::size_t robots = 0;
  std::size_t memory_bytes = 0;  // descriptors, keypoints, index (approximate): PlaceDatabase::memory_bytes()
  std::size_t rehearsals = 0;    // frames rehearsed into a stored scene instead of stored
  std::size_t removed_scenes = 0;  // scenes forgotten (Remove) since the database was made
};

// What Remove did.
struct Removal {
  std::vector<SceneId> scenes;        // the scenes removed, ascending (those present of the ones asked)
  std::size_t landmarks_removed = 0;  // landmarks whose last member went
  std::size_t rehearsals_removed = 0; // rehearsed frames that pointed at them
};

// The stored form of a pipeline result: its salient objects with their
// descriptors as bytes. The id is left to the caller.
StoredScene ToStoredScene(const SceneDescription& scene, const RobotId& robot, double capture_time);

// The descriptors a stored scene keeps: the rows of all its objects.
int StoredDescriptorCount(const StoredScene& scene);

class PlaceDatabase {
 public:
  explicit PlaceDatabase(const PlaceDatabaseOptions& options);  // options must be valid
  ~PlaceDatabase();
  PlaceDatabase(const PlaceDatabase&) = delete;
  PlaceDatabase& operator=(const PlaceDatabase&) = delete;

  // Steps 3-5 for a new frame: picks the index objects, searches the range
  // tree, compares the candidate scenes and says new place or loop(s). Takes
  // a new scene id; changes nothing else. InvalidArgument for an empty robot
  // id or a non-finite time.
  // With `trace`, also says for each of its targets where it was left
  // (slower: for evaluation only).
  Result<Decision> Decide(const SceneDescription& scene, const RobotId& robot,
                          double capture_time, DecisionTrace* trace = nullptr);

  // Makes a decision part of the index. Decisions of one robot must be
  // applied in the order they were decided.
  void Apply(const Decision& decision);

  // Rebuild: the same as Apply for a decision read back from storage.
  // Scene ids must come in increasing order; later Decide calls take ids
  // above the largest restored. The rvalue form takes the scene over
  // instead of copying it.
  void Restore(const Decision& decision) { Apply(decision); }
  void Restore(Decision&& decision);

  // Rebuild, after the decisions: a frame of `robot` captured at
  // `capture_time` that was rehearsed into `into` (the scene's weight and
  // last-seen time come back with the scene), so FindScene and
  // LastCaptureTime know it again.
  void RestoreRehearsal(const RobotId& robot, double capture_time, SceneId into);

  // Rebuild, on a thread that reads decisions ahead of Restore: copies the
  // decision's descriptors into the database's memory now (those in adopted
  // memory stay where they are), so that filling fresh memory runs beside
  // the restoring thread. Changes nothing the index answers from. Thread-safe.
  void PrepareRestore(Decision& decision);

  // Rebuild: descriptors that lie in `memory` (a mapping of the stored
  // descriptors) are kept where they are, never copied, and `memory` lives
  // as long as the database. Call before restoring decisions that point
  // into it. Thread-safe.
  void AdoptDescriptorMemory(ExternalDescriptorMemory memory);

  // The candidate places for an image, ranked by score, at most max_results;
  // every salient object probes the range tree, no time gap applies, and
  // every candidate that passes the geometric check is ranked, below
  // min_score too (a query ranks, it does not decide). Writes nothing.
  Result<std::vector<Loop>> Query(const SceneDescription& scene, int max_results) const;

  // A copy of a stored scene that owns its descriptors, or nullopt.
  std::optional<StoredScene> GetScene(SceneId id) const;

  // The capture time of the robot's latest applied frame, or nullopt for a
  // robot with none (rebuilt by Restore like the rest).
  std::optional<double> LastCaptureTime(const RobotId& robot) const;

  // The robot's scene with exactly this capture time, if one was applied
  // (for a rehearsed frame, the scene it was rehearsed into): how a server
  // recognises a frame sent again after a lost answer.
  std::optional<SceneId> FindScene(const RobotId& robot, double capture_time) const;

  // Forgets scenes (retention, an operator's forget): their objects leave
  // the landmarks (a landmark whose founder goes is represented by its
  // smallest remaining member, one with no member left goes: LandmarkIndex),
  // their descriptors go back to the arena, their robot forgets them (a
  // resend of a forgotten frame is a new frame). Unknown ids are ignored.
  // A decision taken before the removal and applied after it skips what it
  // says of removed scenes, as a rebuild of what storage kept does.
  Removal Remove(std::span<const SceneId> ids);

  // The scenes retention evicts now (RetentionOptions), in eviction order;
  // empty when within the limits or retention is off. Changes nothing.
  std::vector<SceneId> SelectEvictions() const;

  // Approximate bytes held: descriptors, keypoints, scenes, landmarks. O(1).
  std::size_t memory_bytes() const;

  // Walks every scene: O(scenes), so callers poll it, not per frame.
  PlaceDatabaseStats stats() const;
  const PlaceDatabaseOptions& options() const { return options_; }

 private:
  struct RobotState {
    std::deque<SceneId> recent;             // last recent_frames scenes, oldest first
    std::map<double, SceneId> by_capture_time;  // every scene of the robot (a resend is found here)
    std::deque<std::optional<Loop>> recent_best;  // the best loop of each of its last temporal.history frames, newest first
  };
  struct SceneEntry {
    StoredScene scene;
    std::vector<bool> index_object;  // per object: an index object
    double last_matched = 0.0;       // capture time of the latest frame that stored, rehearsed or looped onto it
    double last_loop = -1e300;       // capture time of the latest frame that found a loop with it as one end
    std::size_t bytes = 0;           // its share of memory_bytes()
  };

  void Insert(const Decision& decision, StoredScene scene);
  void Rehearse(const Decision& decision);
  // Retention's bookkeeping: a frame captured at `time` matched the scene (and found a loop with it).
  void Matched(SceneId id, double time, bool by_loop);
  void NoteLoops(const Decision& decision, SceneId query);
  bool Evictable(const SceneEntry& entry, bool spare_recent_loops) const;
  double Uniqueness(const SceneEntry& entry, const std::set<SceneId>& leaving) const;
  void ForgetInRobot(const StoredScene& scene, Removal& removal);
  static std::size_t SceneBytes(const StoredScene& scene);
  std::size_t MemoryBytesLocked() const;  // memory_bytes() with mutex_ held
  const StoredObject* LandmarkObject(const LandmarkId& id) const;  // its representative, or the object itself
  void RememberBestLoop(const Decision& decision, RobotState& robot) const;
  void ConsiderRehearsal(Decision& decision, const StoredScene& earlier, int correspondences) const;
  static void DropWhatARehearsalDoesNotKeep(Decision& decision);
  const StoredObject* FindObject(const ObjectKey& key) const;
  bool IsIndexObject(const ObjectKey& key) const;
  void SelectIndexObjects(Decision& decision, std::vector<std::vector<ObjectKey>>& partners) const;
  std::optional<LandmarkId> LandmarkFor(const StoredObject& object, const std::vector<LandmarkMatch>& matches,
                                        const std::vector<ObjectKey>& partners,
                                        const std::map<ObjectKey, LandmarkId>& pending) const;
  void ScenesOfMatches(const std::vector<LandmarkMatch>& matches, std::set<SceneId>& seen) const;
  // Step 4's search by each of `objects`, their shortlists' descriptors
  // read ahead together (DescriptorArena::ReadAhead).
  std::vector<std::vector<LandmarkMatch>> FindLandmarks(const std::vector<const StoredObject*>& objects) const;
  std::map<SceneId, int> CandidateScenes(Decision& decision,
                                         const std::vector<std::vector<ObjectKey>>& partners) const;
  bool FarEnoughInTime(const StoredScene& c, const StoredScene& m) const;
  bool CountsClose(const StoredScene& c, const StoredScene& m) const;  // step 5's "|O_c| is close to |O_m|"
  using Outcomes = std::map<SceneId, TraceStage>;
  // The robot's previous frame's loops: what temporal support is read from.
  std::vector<Loop> PreviousLoops(const RobotId& robot) const;
  // Per scene next to a previous loop: the scenes those loops closed on, with their best scores.
  using SupportSources = std::map<SceneId, std::map<SceneId, double>>;
  SupportSources TemporalSupport(const std::vector<Loop>& previous) const;
  double SupportOf(const SupportSources& sources, SceneId m, const std::set<SceneId>& confirmed) const;
  struct Compared {
    std::vector<Loop> loops;       // score >= min_score, best first
    std::vector<Loop> hypotheses;  // passed the geometric check, score < min_score
  };
  // Compares the max_candidates + extra_candidates best-voted scenes and
  // the temporal candidates.
  Compared CompareCandidates(const StoredScene& c, const QueryFrame& frame, const std::map<SceneId, int>& votes,
                             const std::vector<Loop>& previous, bool apply_time_gap, int extra_candidates,
                             DecisionStats& stats, Outcomes* outcomes = nullptr) const;
  std::optional<Loop> CompareScenes(const FrameMatcher& matcher_c, const StoredScene& c, const StoredScene& m,
                                    TraceStage& refused_at) const;
  TraceStage WhyNotVoted(const StoredScene& c, const Decision& decision, SceneId m) const;
  void FillTrace(const Decision& decision, const Outcomes& outcomes, DecisionTrace& trace) const;

  const PlaceDatabaseOptions options_;
  mutable std::shared_mutex mutex_;
  // Declared before everything that points into it. Stored scenes' (and
  // so landmarks') descriptor matrices are views into it.
  DescriptorArena arena_;                                              // thread-safe itself
  std::unordered_map<SceneId, SceneEntry, SceneIdHash> scenes_;        // guarded by mutex_
  std::unordered_map<std::string, RobotState> robots_;                 // guarded by mutex_
  std::unordered_map<ObjectKey, LandmarkId, ObjectKeyHash> landmark_of_;  // index object -> landmark; guarded by mutex_
  LandmarkIndex landmarks_;                                            // guarded by mutex_
  std::size_t rehearsals_ = 0;                                         // frames rehearsed; guarded by mutex_
  std::set<std::pair<double, SceneId>> by_last_matched_;               // (last_matched, scene): retention's order; guarded by mutex_
  double newest_capture_time_ = -1e300;                                // of every applied frame; guarded by mutex_
  std::size_t scene_bytes_ = 0;                                        // sum of SceneEntry::bytes; guarded by mutex_
  std::size_t removed_scenes_ = 0;                                     // guarded by mutex_
  std::atomic<std::int64_t> next_scene_id_{1};
};

}  // namespace placerec
