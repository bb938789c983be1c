#include "storage/scene_deleter.h"

#include <tuple>
#include <utility>
#include <vector>

#include "storage/blob_codec.h"
#include "storage/schema.h"

namespace placerec::storage {

void RecentlyDeleted::Add(SceneId id) {
  if (!ids_.insert(id).second) return;
  order_.push_back(id);
  if (order_.size() <= capacity_) return;
  ids_.erase(order_.front());
  order_.pop_front();
}

struct SceneDeleter::Statements {
  Statement scene_loops;
  Statement delete_loop_pairs;
  Statement delete_loop;
  Statement delete_rehearsals;
  Statement object_extents;
  Statement delete_object_assignments;
  Statement decision_promotions;
  Statement delete_decision_assignments;
  Statement next_position;
  Statement insert_assignment;
  Statement delete_features;
  Statement delete_objects;
  Statement delete_thumbnail;
  Statement delete_scene;
  Statement delete_empty_robot;
};

SceneDeleter::SceneDeleter(std::unique_ptr<Statements> statements) : statements_(std::move(statements)) {}
SceneDeleter::SceneDeleter(SceneDeleter&&) noexcept = default;
SceneDeleter& SceneDeleter::operator=(SceneDeleter&&) noexcept = default;
SceneDeleter::~SceneDeleter() = default;

Result<SceneDeleter> SceneDeleter::Prepare(const Connection& connection) {
  const char* const sql[] = {
      "SELECT id FROM loops WHERE query_scene = ?1 UNION SELECT id FROM loops WHERE other_scene = ?1",
      "DELETE FROM loop_pairs WHERE loop_id = ?1",
      "DELETE FROM loops WHERE id = ?1",
      "DELETE FROM rehearsals WHERE scene_id = ?1",
      "SELECT f.descriptor_offset, o.sift_count FROM objects o JOIN object_features f ON f.object_id = o.id "
      "WHERE o.id BETWEEN ?1 AND ?2 AND f.descriptor_offset IS NOT NULL",
      "DELETE FROM landmark_assignments WHERE object_scene = ?1",
      "SELECT object_scene, object_index, landmark_scene, landmark_index FROM landmark_assignments "
      "WHERE decision_scene = ?1 AND object_scene <> ?1 ORDER BY position",
      "DELETE FROM landmark_assignments WHERE decision_scene = ?1",
      "SELECT coalesce(max(position), -1) + 1 FROM landmark_assignments WHERE decision_scene = ?1",
      "INSERT INTO landmark_assignments(decision_scene, position, object_scene, object_index, landmark_scene, "
      "landmark_index) VALUES (?1, ?2, ?1, ?3, ?4, ?5)",
      "DELETE FROM object_features WHERE object_id BETWEEN ?1 AND ?2",
      "DELETE FROM objects WHERE id BETWEEN ?1 AND ?2",
      "DELETE FROM thumbnails WHERE scene_id = ?1",
      "DELETE FROM scenes WHERE id = ?1 RETURNING robot_id",
      "DELETE FROM robots WHERE id = ?1 AND NOT EXISTS (SELECT 1 FROM scenes WHERE robot_id = ?1) "
      "AND NOT EXISTS (SELECT 1 FROM rehearsals WHERE robot_id = ?1)",
  };
  Result<std::vector<Statement>> prepared = PrepareAll(connection, sql);
  if (!prepared.ok()) return prepared.status();
  std::vector<Statement>& s = *prepared;
  return SceneDeleter(std::make_unique<Statements>(Statements{
      std::move(s[0]), std::move(s[1]), std::move(s[2]), std::move(s[3]), std::move(s[4]), std::move(s[5]),
      std::move(s[6]), std::move(s[7]), std::move(s[8]), std::move(s[9]), std::move(s[10]), std::move(s[11]),
      std::move(s[12]), std::move(s[13]), std::move(s[14])}));
}

Status SceneDeleter::DeleteLoops(SceneId scene, ScenesDeleted& deleted) {
  std::vector<std::int64_t> loops;
  {
    StatementUse select(statements_->scene_loops);
    select.Bind(1, scene.value);
    for (;;) {
      Result<bool> row = select.Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      loops.push_back(select.Int64(0));
    }
  }
  for (const std::int64_t loop : loops) {
    StatementUse pairs(statements_->delete_loop_pairs);
    if (Status s = pairs.Bind(1, loop).Run(); !s.ok()) return s;
    StatementUse row(statements_->delete_loop);
    if (Status s = row.Bind(1, loop).Run(); !s.ok()) return s;
  }
  deleted.loops.insert(deleted.loops.end(), loops.begin(), loops.end());
  return Status::Ok();
}

Status SceneDeleter::FreeDescriptors(SceneId scene, DescriptorSpace& space, ScenesDeleted& deleted) {
  std::vector<std::pair<std::int64_t, std::int64_t>> extents;  // (offset, bytes)
  {
    StatementUse select(statements_->object_extents);
    select.Bind(1, ObjectRowId(ObjectKey{scene, 0})).Bind(2, ObjectRowId(ObjectKey{scene, kObjectsPerScene - 1}));
    for (;;) {
      Result<bool> row = select.Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      extents.emplace_back(select.Int64(0), select.Int64(1) * kDescriptorBytes);
    }
  }
  for (const auto& [offset, bytes] : extents) {
    if (Status s = space.Free(offset, bytes); !s.ok()) return s;
    deleted.descriptor_bytes += bytes;
  }
  return Status::Ok();
}

// The scene's decision promoted earlier objects that stay: their
// assignments move to their own scene's decision.
Status SceneDeleter::KeepPromotions(SceneId scene) {
  std::vector<std::tuple<std::int64_t, int, std::int64_t, int>> kept;  // object scene, index, landmark scene, index
  {
    StatementUse select(statements_->decision_promotions);
    select.Bind(1, scene.value);
    for (;;) {
      Result<bool> row = select.Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      kept.emplace_back(select.Int64(0), select.Int(1), select.Int64(2), select.Int(3));
    }
  }
  {
    StatementUse erase(statements_->delete_decision_assignments);
    if (Status s = erase.Bind(1, scene.value).Run(); !s.ok()) return s;
  }
  for (const auto& [object_scene, object_index, landmark_scene, landmark_index] : kept) {
    std::int64_t position = 0;
    {
      StatementUse next(statements_->next_position);
      Result<bool> row = next.Bind(1, object_scene).Step();
      if (!row.ok()) return row.status();
      position = next.Int64(0);
    }
    StatementUse insert(statements_->insert_assignment);
    insert.Bind(1, object_scene).Bind(2, position).Bind(3, object_index).Bind(4, landmark_scene).Bind(5, landmark_index);
    if (Status s = insert.Run(); !s.ok()) return s;
  }
  return Status::Ok();
}

// False when the scene is not stored.
Result<bool> SceneDeleter::DeleteOne(SceneId scene, DescriptorSpace& space, ScenesDeleted& deleted) {
  if (Status s = DeleteLoops(scene, deleted); !s.ok()) return s;
  {
    StatementUse rehearsals(statements_->delete_rehearsals);
    if (Status s = rehearsals.Bind(1, scene.value).Run(); !s.ok()) return s;
    deleted.rehearsals += rehearsals.Changes();
  }
  {
    StatementUse assignments(statements_->delete_object_assignments);
    if (Status s = assignments.Bind(1, scene.value).Run(); !s.ok()) return s;
  }
  if (Status s = KeepPromotions(scene); !s.ok()) return s;
  if (Status s = FreeDescriptors(scene, space, deleted); !s.ok()) return s;
  const std::int64_t first = ObjectRowId(ObjectKey{scene, 0});
  const std::int64_t last = ObjectRowId(ObjectKey{scene, kObjectsPerScene - 1});
  for (Statement* rows : {&statements_->delete_features, &statements_->delete_objects}) {
    StatementUse erase(*rows);
    if (Status s = erase.Bind(1, first).Bind(2, last).Run(); !s.ok()) return s;
  }
  {
    StatementUse thumbnail(statements_->delete_thumbnail);
    if (Status s = thumbnail.Bind(1, scene.value).Run(); !s.ok()) return s;
  }
  std::int64_t robot = 0;
  {
    StatementUse erase(statements_->delete_scene);
    Result<bool> row = erase.Bind(1, scene.value).Step();
    if (!row.ok()) return row.status();
    if (!*row) return false;
    robot = erase.Int64(0);
    if (Result<bool> done = erase.Step(); !done.ok()) return done.status();
  }
  StatementUse empty_robot(statements_->delete_empty_robot);
  if (Status s = empty_robot.Bind(1, robot).Run(); !s.ok()) return s;
  return true;
}

Result<ScenesDeleted> SceneDeleter::Delete(std::span<const SceneId> ids, DescriptorSpace& space) {
  ScenesDeleted deleted;
  for (const SceneId id : ids) {
    Result<bool> was_stored = DeleteOne(id, space, deleted);
    if (!was_stored.ok()) return was_stored.status();
    if (*was_stored) deleted.scenes.push_back(id);
  }
  return deleted;
}

}  // namespace placerec::storage
