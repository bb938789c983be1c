#include "storage/operator_reads.h"

#include <cmath>
#include <string>
#include <utility>

#include "storage/schema.h"

namespace placerec::storage {
namespace {

// The columns of a SceneSummary, for a query over `scenes s JOIN robots r`.
#define PLACEREC_SCENE_SUMMARY_COLUMNS                                                                      \
  "s.id, r.name, s.capture_time, s.receive_time, s.width, s.height, s.sift_total, s.stored_descriptors, "  \
  "s.object_count, "                                                                                        \
  "(SELECT count(*) FROM objects o WHERE o.id >= s.id * 65536 AND o.id < (s.id + 1) * 65536 AND o.is_index = 1), " \
  "EXISTS (SELECT 1 FROM thumbnails t WHERE t.scene_id = s.id), s.weight, coalesce(s.last_seen, s.capture_time)"

// A loop with both its scenes' robots and times, for ListLoops (?1 after id,
// ?2 ?3 found-time window, ?4 robot or NULL, ?6 scene or NULL); ORDER BY and
// LIMIT ?5 follow.
#define PLACEREC_LOOPS_SELECT                                                                                   \
  "SELECT l.id, l.query_scene, qr.name, qs.capture_time, l.other_scene, mr.name, ms.capture_time, l.score, "   \
  "l.inliers, l.found_time FROM loops l "                                                                       \
  "JOIN scenes qs ON qs.id = l.query_scene JOIN robots qr ON qr.id = qs.robot_id "                              \
  "JOIN scenes ms ON ms.id = l.other_scene JOIN robots mr ON mr.id = ms.robot_id "                              \
  "WHERE l.id > ?1 AND l.found_time >= ?2 AND l.found_time < ?3 AND (?4 IS NULL OR qr.name = ?4 OR mr.name = ?4) " \
  "AND (?6 IS NULL OR l.query_scene = ?6 OR l.other_scene = ?6) "

SceneSummary ReadSummary(const StatementUse& row) {
  SceneSummary s;
  s.id = SceneId{row.Int64(0)};
  s.robot = RobotId{std::string(row.Text(1))};
  s.capture_time = row.Double(2);
  s.receive_time = row.Double(3);
  s.image_size = cv::Size(row.Int(4), row.Int(5));
  s.sift_total = row.Int(6);
  s.stored_descriptors = row.Int(7);
  s.object_count = row.Int(8);
  s.index_object_count = row.Int(9);
  s.has_thumbnail = row.Int(10) != 0;
  s.weight = row.Int(11);
  s.last_seen = row.Double(12);
  return s;
}

Status CheckLimit(int limit) {
  if (limit < 1 || limit > kMaxListLimit) {
    return InvalidArgumentError("limit must be in [1, " + std::to_string(kMaxListLimit) + "], got " +
                                std::to_string(limit));
  }
  return Status::Ok();
}

}  // namespace

struct OperatorReads::Statements {
  Statement scene;
  Statement scenes_of_robot;
  Statement objects;
  Statement thumbnail;
  Statement loops;
  Statement newest_loops;
  Statement loop_pairs;
  Statement counts;
  Statement robots;
  Statement select_scenes;
};

OperatorReads::OperatorReads(Connection& connection, std::unique_ptr<Statements> statements)
    : connection_(&connection), statements_(std::move(statements)) {}
OperatorReads::OperatorReads(OperatorReads&&) noexcept = default;
OperatorReads& OperatorReads::operator=(OperatorReads&&) noexcept = default;
OperatorReads::~OperatorReads() = default;

Result<OperatorReads> OperatorReads::Prepare(Connection& connection) {
  const char* const sql[] = {
      "SELECT " PLACEREC_SCENE_SUMMARY_COLUMNS " FROM scenes s JOIN robots r ON r.id = s.robot_id WHERE s.id = ?1",
      "SELECT " PLACEREC_SCENE_SUMMARY_COLUMNS
      " FROM scenes s JOIN robots r ON r.id = s.robot_id "
      "WHERE s.robot_id = (SELECT id FROM robots WHERE name = ?1) AND s.id > ?2 ORDER BY s.id LIMIT ?3",
      "SELECT idx, bbox_x, bbox_y, bbox_width, bbox_height, area, saliency, sift_count, is_index, landmark_scene, "
      "landmark_index FROM objects WHERE id >= ?1 AND id < ?2 ORDER BY id",
      "SELECT jpeg FROM thumbnails WHERE scene_id = ?1",
      PLACEREC_LOOPS_SELECT "ORDER BY l.id LIMIT ?5",
      PLACEREC_LOOPS_SELECT "ORDER BY l.id DESC LIMIT ?5",
      "SELECT query_index, other_index, correspondences FROM loop_pairs WHERE loop_id = ?1 ORDER BY position",
      "SELECT (SELECT count(*) FROM robots), (SELECT count(*) FROM scenes), "
      "(SELECT coalesce(sum(object_count), 0) FROM scenes), (SELECT count(*) FROM objects WHERE is_index = 1), "
      "(SELECT coalesce(sum(stored_descriptors), 0) FROM scenes), (SELECT count(*) FROM loops), "
      "(SELECT count(*) FROM rehearsals), (SELECT coalesce(sum(bytes), 0) FROM descriptor_free)",
      // One pass over scenes and one over loops, whatever the number of robots.
      "WITH ends(robot_id, loop_id) AS ("
      "  SELECT s.robot_id, l.id FROM loops l JOIN scenes s ON s.id = l.query_scene "
      "  UNION SELECT s.robot_id, l.id FROM loops l JOIN scenes s ON s.id = l.other_scene), "
      "loop_counts(robot_id, loops) AS (SELECT robot_id, count(*) FROM ends GROUP BY robot_id), "
      "scene_counts(robot_id, scenes, last_capture) AS "
      "  (SELECT robot_id, count(*), max(capture_time) FROM scenes GROUP BY robot_id) "
      "SELECT r.name, c.scenes, c.last_capture, coalesce(lc.loops, 0) FROM scene_counts c "
      "JOIN robots r ON r.id = c.robot_id LEFT JOIN loop_counts lc ON lc.robot_id = c.robot_id "
      "ORDER BY r.name LIMIT ?1",
      "SELECT s.id FROM scenes s WHERE (?1 IS NULL OR s.robot_id = (SELECT id FROM robots WHERE name = ?1)) "
      "AND s.capture_time >= ?2 AND s.capture_time < ?3 ORDER BY s.id",
  };
#undef PLACEREC_SCENE_SUMMARY_COLUMNS
#undef PLACEREC_LOOPS_SELECT
  Result<std::vector<Statement>> prepared = PrepareAll(connection, sql);
  if (!prepared.ok()) return prepared.status();
  std::vector<Statement>& s = *prepared;
  return OperatorReads(connection, std::make_unique<Statements>(Statements{
                                       std::move(s[0]), std::move(s[1]), std::move(s[2]), std::move(s[3]),
                                       std::move(s[4]), std::move(s[5]), std::move(s[6]), std::move(s[7]),
                                       std::move(s[8]), std::move(s[9])}));
}

Result<std::vector<ObjectSummary>> OperatorReads::Objects(SceneId id) {
  StatementUse use(statements_->objects);
  use.Bind(1, ObjectRowId(ObjectKey{id, 0})).Bind(2, ObjectRowId(ObjectKey{SceneId{id.value + 1}, 0}));
  std::vector<ObjectSummary> objects;
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) return objects;
    ObjectSummary& o = objects.emplace_back();
    o.index = use.Int(0);
    o.bbox = cv::Rect(use.Int(1), use.Int(2), use.Int(3), use.Int(4));
    o.area = use.Double(5);
    o.saliency = use.Double(6);
    o.sift_count = use.Int(7);
    o.index_object = use.Int(8) != 0;
    if (!use.IsNull(9)) o.landmark = LandmarkId{SceneId{use.Int64(9)}, use.Int(10)};
  }
}

Result<SceneDetails> OperatorReads::GetScene(SceneId id) {
  Result<Transaction> snapshot = Transaction::Begin(*connection_, TransactionKind::kDeferred);
  if (!snapshot.ok()) return snapshot.status();
  SceneDetails details;
  {
    StatementUse use(statements_->scene);
    Result<bool> row = use.Bind(1, id.value).Step();
    if (!row.ok()) return row.status();
    if (!*row) return NotFoundError("scene " + std::to_string(id.value) + " is not stored");
    details.summary = ReadSummary(use);
  }
  Result<std::vector<ObjectSummary>> objects = Objects(id);
  if (!objects.ok()) return objects.status();
  details.objects = std::move(*objects);
  if (details.summary.has_thumbnail) {
    StatementUse use(statements_->thumbnail);
    Result<bool> row = use.Bind(1, id.value).Step();
    if (!row.ok()) return row.status();
    if (*row) details.thumbnail_jpeg.assign(use.Blob(0).begin(), use.Blob(0).end());
  }
  if (Status s = snapshot->Commit(); !s.ok()) return s;
  return details;
}

Result<std::vector<SceneSummary>> OperatorReads::ListScenes(const RobotId& robot, SceneId after, int limit) {
  if (Status s = CheckLimit(limit); !s.ok()) return s;
  StatementUse use(statements_->scenes_of_robot);
  use.Bind(1, robot.value).Bind(2, after.value).Bind(3, limit);
  std::vector<SceneSummary> scenes;
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) return scenes;
    scenes.push_back(ReadSummary(use));
  }
}

Status OperatorReads::LoopPairs(std::int64_t loop_id, std::vector<ObjectPair>& pairs) {
  StatementUse use(statements_->loop_pairs);
  use.Bind(1, loop_id);
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status::Ok();
    pairs.push_back(ObjectPair{use.Int(0), use.Int(1), use.Int(2)});
  }
}

Result<std::vector<LoopRecord>> OperatorReads::ListLoops(const LoopFilter& filter) {
  if (Status s = CheckLimit(filter.limit); !s.ok()) return s;
  if (std::isnan(filter.since) || std::isnan(filter.until)) return InvalidArgumentError("time bounds are NaN");
  if (filter.after_id < 0) return InvalidArgumentError("after_id must be >= 0");
  if (filter.robot && filter.robot->value.empty()) return InvalidArgumentError("robot id is empty");
  if (filter.scene && filter.scene->value <= 0) return InvalidArgumentError("scene id must be > 0");
  Result<Transaction> snapshot = Transaction::Begin(*connection_, TransactionKind::kDeferred);
  if (!snapshot.ok()) return snapshot.status();
  std::vector<LoopRecord> loops;
  {
    StatementUse use(filter.newest_first ? statements_->newest_loops : statements_->loops);
    use.Bind(1, filter.after_id).Bind(2, filter.since).Bind(3, filter.until).Bind(5, filter.limit);
    if (filter.robot) {
      use.Bind(4, filter.robot->value);
    } else {
      use.BindNull(4);
    }
    if (filter.scene) {
      use.Bind(6, filter.scene->value);
    } else {
      use.BindNull(6);
    }
    for (;;) {
      Result<bool> row = use.Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      LoopRecord& r = loops.emplace_back();
      r.id = use.Int64(0);
      r.query_scene = SceneId{use.Int64(1)};
      r.query_robot = RobotId{std::string(use.Text(2))};
      r.query_capture_time = use.Double(3);
      r.loop.scene = SceneId{use.Int64(4)};
      r.loop.robot = RobotId{std::string(use.Text(5))};
      r.loop.capture_time = use.Double(6);
      r.loop.score = use.Double(7);
      r.loop.inliers = use.Int(8);
      r.found_time = use.Double(9);
    }
  }
  for (LoopRecord& r : loops) {
    if (Status s = LoopPairs(r.id, r.loop.pairs); !s.ok()) return s;
  }
  if (Status s = snapshot->Commit(); !s.ok()) return s;
  return loops;
}

Result<std::vector<RobotSummary>> OperatorReads::ListRobots(int limit) {
  if (Status s = CheckLimit(limit); !s.ok()) return s;
  StatementUse use(statements_->robots);
  use.Bind(1, limit);
  std::vector<RobotSummary> robots;
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) return robots;
    RobotSummary& r = robots.emplace_back();
    r.robot = RobotId{std::string(use.Text(0))};
    r.scenes = use.Int64(1);
    r.last_capture_time = use.Double(2);
    r.loops = use.Int64(3);
  }
}

Result<StoreCounts> OperatorReads::Counts() {
  StatementUse use(statements_->counts);
  Result<bool> row = use.Step();
  if (!row.ok()) return row.status();
  if (!*row) return InternalError("counts returned no row");
  StoreCounts counts;
  counts.robots = use.Int64(0);
  counts.scenes = use.Int64(1);
  counts.objects = use.Int64(2);
  counts.index_objects = use.Int64(3);
  counts.descriptors = use.Int64(4);
  counts.loops = use.Int64(5);
  counts.rehearsals = use.Int64(6);
  counts.descriptor_free_bytes = use.Int64(7);
  return counts;
}

Result<std::vector<SceneId>> OperatorReads::SelectScenes(const SceneSelection& selection) {
  Result<Transaction> snapshot = Transaction::Begin(*connection_, TransactionKind::kDeferred);
  if (!snapshot.ok()) return snapshot.status();
  StatementUse use(statements_->select_scenes);
  if (selection.robot) {
    use.Bind(1, selection.robot->value);
  } else {
    use.BindNull(1);
  }
  use.Bind(2, selection.from).Bind(3, selection.until);
  std::vector<SceneId> ids;
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    ids.push_back(SceneId{use.Int64(0)});
  }
  return ids;
}

}  // namespace placerec::storage
