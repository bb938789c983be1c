// The durable mirror of the place database (architecture.md, "storage/"):
// every frame's decision goes into one transaction, and at start-up the
// in-memory index is rebuilt from it by replaying the stored decisions.
//
//   Result<std::unique_ptr<Store>> store = OpenSqliteStore(SqliteStoreOptions{.path = "placerec.db"});
//   if (!store.ok()) return store.status();
//   PlaceDatabase db(options);
//   Result<RebuildReport> rebuilt = RebuildIndex(**store, db);   // before serving
//   ...
//   Result<Decision> d = db.Decide(scene, robot, t);
//   Result<FrameWritten> written = (*store)->WriteFrame(FrameRecord{*d, now, thumbnail});
//   if (written.ok()) db.Apply(*d);    // the robot is answered only now
//
// Thread-safe: every method may be called from any thread at once. Writes
// are serialised through one writer thread (group commit); reads use their
// own connections and never wait behind the writer.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/place_types.h"
#include "core/places/descriptor_arena.h"
#include "core/places/place_database.h"
#include "core/status.h"

namespace placerec {

// One frame as it is made durable: the decision (scene, objects with their
// descriptors and keypoints, index objects, landmark assignments, loops) and
// what operators see beside it.
struct FrameRecord {
  Decision decision;
  double receive_time = 0.0;                 // seconds since the Unix epoch, when the server got the frame
  std::vector<std::uint8_t> thumbnail_jpeg;  // small JPEG for operators; empty when thumbnails are off
};

// A loop as stored and listed: the frame that found it and the earlier scene.
struct LoopRecord {
  std::int64_t id = 0;            // positive, increasing in the order loops were committed
  SceneId query_scene;            // c, the frame that closed the loop
  RobotId query_robot;
  double query_capture_time = 0.0;
  Loop loop;                      // m, its robot and time, score, pairs, inliers
  double found_time = 0.0;        // receive time of the frame c, seconds since the Unix epoch
};

// A frame rehearsed into a stored scene instead of stored (Decision::rehearsal).
struct RehearsalRecord {
  RobotId robot;
  double capture_time = 0.0;  // the frame's
  SceneId into;               // the scene it strengthened
};

// What a committed write gave back.
struct FrameWritten {
  std::vector<LoopRecord> loops;  // the frame's loops with their new ids, in Decision order
  int frames_in_transaction = 0;  // group commit: how many frames shared the commit
};

// A stored object's metadata (descriptors are left out of operator reads).
struct ObjectSummary {
  int index = 0;
  cv::Rect bbox;
  double area = 0.0;
  double saliency = 0.0;
  int sift_count = 0;
  bool index_object = false;             // in the range tree (now; promotions included)
  std::optional<LandmarkId> landmark;    // its landmark, for index objects
};

// A stored scene as operators see it.
struct SceneSummary {
  SceneId id;
  RobotId robot;
  double capture_time = 0.0;
  double receive_time = 0.0;
  cv::Size image_size;
  int sift_total = 0;          // keypoints detected in the frame
  int stored_descriptors = 0;  // descriptors of its salient objects (what is kept)
  int object_count = 0;        // salient objects
  int index_object_count = 0;
  bool has_thumbnail = false;
  int weight = 1;              // frames of its place: 1 + those rehearsed into it
  double last_seen = 0.0;      // the latest of them's capture time, seconds
};

struct SceneDetails {
  SceneSummary summary;
  std::vector<ObjectSummary> objects;
  std::vector<std::uint8_t> thumbnail_jpeg;  // empty when none was stored
};

// A robot as operators see it (the web view's robots table).
struct RobotSummary {
  RobotId robot;
  std::int64_t scenes = 0;         // its stored scenes
  double last_capture_time = 0.0;  // its latest stored scene's capture time, seconds
  std::int64_t loops = 0;          // loops either of whose scenes is its (a loop inside the robot counts once)
};

// Which loops to list. A loop matches a robot when either of its scenes is that robot's.
struct LoopFilter {
  std::optional<RobotId> robot;                                       // any robot when unset
  std::optional<SceneId> scene;                                       // only loops either of whose scenes is this one
  double since = -std::numeric_limits<double>::infinity();           // found_time >= since
  double until = std::numeric_limits<double>::infinity();            // found_time < until
  std::int64_t after_id = 0;                                          // only ids > after_id (paging, WatchLoops catch-up)
  int limit = 100;                                                    // at most this many, ascending id
  bool newest_first = false;                                          // descending id: the newest `limit` of them
};

// Which stored scenes an operator's forget names: a robot's, those captured
// in [from, until), or a robot's in that range.
struct SceneSelection {
  std::optional<RobotId> robot;                                  // any robot when unset
  double from = -std::numeric_limits<double>::infinity();       // capture_time >= from
  double until = std::numeric_limits<double>::infinity();       // capture_time < until
};

// What a deletion removed (DeleteScenes).
struct ScenesDeleted {
  std::vector<SceneId> scenes;      // the deleted scenes, in the order asked
  std::vector<std::int64_t> loops;  // ids of the loops that had one of them as an end
  std::int64_t rehearsals = 0;      // rehearsed frames that pointed at them
  std::int64_t descriptor_bytes = 0;  // descriptor file bytes freed for reuse
};

struct StoreCounts {
  std::int64_t robots = 0;
  std::int64_t scenes = 0;
  std::int64_t objects = 0;
  std::int64_t index_objects = 0;
  std::int64_t descriptors = 0;
  std::int64_t loops = 0;
  std::int64_t rehearsals = 0;             // frames rehearsed into a stored scene instead of stored
  std::int64_t file_bytes = 0;             // main database file
  std::int64_t wal_bytes = 0;              // the -wal file
  std::int64_t descriptor_file_bytes = 0;  // the -descriptors file (descriptor_file.h)
  std::int64_t descriptor_free_bytes = 0;  // of which free extents left by deleted scenes, reused first
};

class Store {
 public:
  virtual ~Store() = default;

  // Makes one frame durable: all of it in one transaction or nothing. Returns
  // only after the commit that holds it (several frames may share one commit).
  // On error nothing of the frame is stored and the store stays usable
  // (a full disk gives RESOURCE_EXHAUSTED; writing works again once there is room).
  virtual Result<FrameWritten> WriteFrame(FrameRecord frame) = 0;

  // Calls visit with every stored decision in increasing scene id, as
  // PlaceDatabase::Restore takes them (scene with descriptors and keypoints,
  // index_object, promoted, landmark_of, loops). Stops at the first error of
  // visit or of the read. The descriptors are the decisions' own copies.
  Status ForEachDecision(const std::function<Status(Decision&&)>& visit) { return ForEachDecision(visit, nullptr); }

  // The same, with the descriptors of the descriptor file left where they
  // are (a rebuild): read-only views into a mapping of it, which `adopt`
  // gets once, before the first decision, and must keep as long as a view
  // is used (PlaceDatabase::AdoptDescriptorMemory). Without `adopt`, copies.
  virtual Status ForEachDecision(const std::function<Status(Decision&&)>& visit,
                                 const std::function<void(ExternalDescriptorMemory)>& adopt) = 0;

  // Calls visit with every stored rehearsal, robot by robot in capture
  // order (a rebuild gives them to PlaceDatabase::RestoreRehearsal).
  virtual Status ForEachRehearsal(const std::function<Status(const RehearsalRecord&)>& visit) = 0;

  // A scene's metadata, objects and thumbnail; NOT_FOUND when absent.
  virtual Result<SceneDetails> GetScene(SceneId id) = 0;
  // A robot's scenes with id > after, ascending, at most limit.
  virtual Result<std::vector<SceneSummary>> ListScenes(const RobotId& robot, SceneId after, int limit) = 0;
  virtual Result<std::vector<LoopRecord>> ListLoops(const LoopFilter& filter) = 0;
  // The robots with a stored scene, by robot id, at most limit.
  virtual Result<std::vector<RobotSummary>> ListRobots(int limit) = 0;
  virtual Result<StoreCounts> Counts() = 0;

  // Deletes scenes in one transaction (retention, an operator's forget):
  // each scene with its objects, descriptors (their extents reused by later
  // frames), thumbnail, rehearsals and every loop either end of which it is;
  // unknown ids are skipped. Queued behind the frames before it. Frames
  // decided before the deletion and written after it drop what they say
  // of the deleted scenes (a loop, a promotion, an assignment of their
  // objects) as PlaceDatabase::Apply does, instead of being refused.
  virtual Result<ScenesDeleted> DeleteScenes(std::vector<SceneId> ids) = 0;

  // The ids of the stored scenes a selection names, ascending.
  virtual Result<std::vector<SceneId>> SelectScenes(const SceneSelection& selection) = 0;

  // Blocks until everything queued is committed; later writes still work.
  virtual Status Flush() = 0;
};

enum class SyncMode {
  kFull,    // an acknowledged frame survives power loss (one fsync of the WAL per commit)
  kNormal,  // survives a process crash; a power loss may lose the last commits
};

struct SqliteStoreOptions {
  std::string path = "placerec.db";     // database file; created when absent
  SyncMode sync = SyncMode::kFull;       // PRAGMA synchronous; FULL because frames are acknowledged
  int busy_timeout_ms = 5000;            // PRAGMA busy_timeout on every connection
  bool full_integrity_check = false;     // at open: integrity_check instead of quick_check
  int max_frames_per_transaction = 64;   // group commit: frames taken from the queue per transaction
  int max_queued_frames = 256;           // writer queue bound; WriteFrame answers RESOURCE_EXHAUSTED when full
  int read_connections = 2;              // pool of read-only connections for operator reads
  int wal_autocheckpoint_pages = 1000;   // PRAGMA wal_autocheckpoint
  std::int64_t wal_truncate_bytes = 64 << 20;  // after a commit leaves the -wal larger, checkpoint(TRUNCATE)
  Status Validate() const;
};

// Opens (creating or migrating) a database: checks it (quick_check), refuses
// a newer schema version or a file that is not a placerec database (leaving
// it untouched), sets WAL and the options above, starts the writer thread.
Result<std::unique_ptr<Store>> OpenSqliteStore(const SqliteStoreOptions& options);

// What a rebuild found and how long it took.
struct RebuildReport {
  std::int64_t scenes = 0;
  std::int64_t objects = 0;
  std::int64_t index_objects = 0;
  std::int64_t descriptors = 0;
  std::int64_t loops = 0;
  std::int64_t rehearsals = 0;
  double seconds = 0.0;
};

// Replays every stored decision into an empty database (PlaceDatabase::Restore)
// and logs the report.
Result<RebuildReport> RebuildIndex(Store& store, PlaceDatabase& database);

}  // namespace placerec
