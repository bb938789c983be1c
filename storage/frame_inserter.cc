#include "storage/frame_inserter.h"

#include <string>
#include <utility>

#include "storage/blob_codec.h"
#include "storage/schema.h"

namespace placerec::storage {
struct FrameInserter::Statements {
  Statement find_robot;
  Statement insert_robot;
  Statement insert_scene;
  Statement insert_thumbnail;
  Statement insert_object;
  Statement insert_features;
  Statement promote;
  Statement landmark_of_row;
  Statement insert_assignment;
  Statement loop_scene;
  Statement insert_loop;
  Statement insert_pair;
  Statement set_descriptor_end;
  Statement rehearse_scene;
  Statement insert_rehearsal;
  Statement landmark_member;
};

FrameInserter::FrameInserter(std::unique_ptr<Statements> statements) : statements_(std::move(statements)) {}
FrameInserter::FrameInserter(FrameInserter&&) noexcept = default;
FrameInserter& FrameInserter::operator=(FrameInserter&&) noexcept = default;
FrameInserter::~FrameInserter() = default;

Result<FrameInserter> FrameInserter::Prepare(const Connection& connection) {
  const char* const sql[] = {
      "SELECT id FROM robots WHERE name = ?1",
      "INSERT INTO robots(name) VALUES (?1)",
      "INSERT INTO scenes(id, robot_id, capture_time, receive_time, width, height, sift_total, object_count, "
      "stored_descriptors) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
      "INSERT INTO thumbnails(scene_id, jpeg) VALUES (?1, ?2)",
      "INSERT INTO objects(id, scene_id, idx, sift_count, bbox_x, bbox_y, bbox_width, bbox_height, area, saliency, "
      "is_index, landmark_scene, landmark_index) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)",
      "INSERT INTO object_features(object_id, descriptors, keypoints, descriptor_offset) VALUES (?1, ?2, ?3, ?4)",
      "UPDATE objects SET is_index = 1, landmark_scene = ?2, landmark_index = ?3 WHERE id = ?1 AND is_index = 0",
      "SELECT landmark_scene, landmark_index FROM objects WHERE id = ?1",
      "INSERT INTO landmark_assignments(decision_scene, position, object_scene, object_index, landmark_scene, "
      "landmark_index) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
      "SELECT r.name, s.capture_time, s.object_count FROM scenes s JOIN robots r ON r.id = s.robot_id "
      "WHERE s.id = ?1",
      "INSERT INTO loops(query_scene, other_scene, score, inliers, found_time) VALUES (?1, ?2, ?3, ?4, ?5)",
      "INSERT INTO loop_pairs(loop_id, position, query_index, other_index, correspondences) "
      "VALUES (?1, ?2, ?3, ?4, ?5)",
      "UPDATE descriptor_file SET end_offset = ?1 WHERE id = 1",
      "UPDATE scenes SET weight = weight + 1, last_seen = max(coalesce(last_seen, capture_time), ?3) "
      "WHERE id = ?1 AND robot_id = ?2 RETURNING capture_time",
      "INSERT INTO rehearsals(robot_id, capture_time, scene_id, receive_time, overlap) VALUES (?1, ?2, ?3, ?4, ?5)",
      "SELECT 1 FROM objects WHERE landmark_scene = ?1 AND landmark_index = ?2 AND is_index = 1 LIMIT 1",
  };
  Result<std::vector<Statement>> prepared = PrepareAll(connection, sql);
  if (!prepared.ok()) return prepared.status();
  std::vector<Statement>& s = *prepared;
  return FrameInserter(std::make_unique<Statements>(
      Statements{std::move(s[0]), std::move(s[1]), std::move(s[2]), std::move(s[3]), std::move(s[4]), std::move(s[5]),
                 std::move(s[6]), std::move(s[7]), std::move(s[8]), std::move(s[9]), std::move(s[10]),
                 std::move(s[11]), std::move(s[12]), std::move(s[13]), std::move(s[14]), std::move(s[15])}));
}

Result<std::int64_t> FrameInserter::RobotRow(const RobotId& robot) {
  {
    StatementUse find(statements_->find_robot);
    Result<bool> row = find.Bind(1, robot.value).Step();
    if (!row.ok()) return row.status();
    if (*row) return find.Int64(0);
  }
  StatementUse insert(statements_->insert_robot);
  if (Status s = insert.Bind(1, robot.value).Run(); !s.ok()) return s;
  return insert.LastInsertRowId();
}

Status FrameInserter::InsertScene(const FrameRecord& frame, std::int64_t robot_row) {
  const StoredScene& scene = frame.decision.scene;
  StatementUse insert(statements_->insert_scene);
  insert.Bind(1, scene.id.value)
      .Bind(2, robot_row)
      .Bind(3, scene.capture_time)
      .Bind(4, frame.receive_time)
      .Bind(5, scene.image_size.width)
      .Bind(6, scene.image_size.height)
      .Bind(7, scene.sift_total)
      .Bind(8, static_cast<int>(scene.objects.size()))
      .Bind(9, StoredDescriptorCount(scene));
  if (Status s = insert.Run(); !s.ok()) {
    if (s.code() == StatusCode::kAlreadyExists) {
      return Status(StatusCode::kAlreadyExists, "scene " + std::to_string(scene.id.value) + " is already stored");
    }
    return s;
  }
  if (frame.thumbnail_jpeg.empty()) return Status::Ok();
  StatementUse thumbnail(statements_->insert_thumbnail);
  return thumbnail.Bind(1, scene.id.value).BindBlob(2, frame.thumbnail_jpeg).Run();
}

Status FrameInserter::InsertObjects(const Decision& decision, const FrameLandmarks& landmarks,
                                    DescriptorFile& descriptors, DescriptorSpace& space) {
  const StoredScene& scene = decision.scene;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const StoredObject& o = scene.objects[i];
    const std::int64_t row = ObjectRowId(ObjectKey{scene.id, static_cast<int>(i)});
    {
      StatementUse insert(statements_->insert_object);
      insert.Bind(1, row)
          .Bind(2, scene.id.value)
          .Bind(3, static_cast<int>(i))
          .Bind(4, o.sift_count())
          .Bind(5, o.bbox.x)
          .Bind(6, o.bbox.y)
          .Bind(7, o.bbox.width)
          .Bind(8, o.bbox.height)
          .Bind(9, o.area)
          .Bind(10, o.saliency)
          .Bind(11, decision.index_object[i] ? 1 : 0);
      if (const std::optional<LandmarkId>& landmark = landmarks.of_object[i]) {
        insert.Bind(12, landmark->scene.value).Bind(13, landmark->index);
      } else {
        insert.BindNull(12).BindNull(13);
      }
      if (Status s = insert.Run(); !s.ok()) return s;
    }
    Result<std::int64_t> offset = space.Place(DescriptorBytes(o.descriptors, scratch_), descriptors);
    if (!offset.ok()) return offset.status();
    StatementUse features(statements_->insert_features);
    features.Bind(1, row).BindBlob(2, {}).BindBlob(3, KeypointBytes(o.keypoints)).Bind(4, *offset);
    if (Status s = features.Run(); !s.ok()) return s;
  }
  return Status::Ok();
}

// An earlier object becomes an index object: it must be stored and not one
// already (unless its scene was deleted since the decision).
Status FrameInserter::Promote(const Decision& decision, const FrameLandmarks& landmarks,
                              const RecentlyDeleted& deleted) {
  for (std::size_t k = 0; k < decision.promoted.size(); ++k) {
    const ObjectKey& key = decision.promoted[k];
    if (deleted.Contains(key.scene)) continue;
    const LandmarkId& landmark = landmarks.of_promoted[k];
    StatementUse update(statements_->promote);
    update.Bind(1, ObjectRowId(key)).Bind(2, landmark.scene.value).Bind(3, landmark.index);
    if (Status s = update.Run(); !s.ok()) return s;
    if (update.Changes() != 1) {
      return InvalidFrame(decision.scene, "promoted object " + KeyText(key) + " is not stored or is already an index object");
    }
  }
  return Status::Ok();
}

// A landmark is a stored object that founded it (its own landmark is
// itself); once that object is deleted, while any stored object belongs to
// it; or, when its last member was deleted since the decision, this
// frame's object founds it again.
Status FrameInserter::CheckLandmark(const Decision& decision, const ObjectKey& object, const LandmarkId& landmark,
                                    const RecentlyDeleted& deleted) {
  {
    StatementUse founder(statements_->landmark_of_row);
    Result<bool> row = founder.Bind(1, ObjectRowId(landmark)).Step();
    if (!row.ok()) return row.status();
    if (*row) {
      if (!founder.IsNull(0) && founder.Int64(0) == landmark.scene.value && founder.Int(1) == landmark.index) {
        return Status::Ok();
      }
      return InvalidFrame(decision.scene, "landmark " + KeyText(landmark) + " of " + KeyText(object) +
                                             " is not a stored object founding a landmark (it belongs to another)");
    }
  }
  StatementUse member(statements_->landmark_member);
  Result<bool> row = member.Bind(1, landmark.scene.value).Bind(2, landmark.index).Step();
  if (!row.ok()) return row.status();
  if (*row || deleted.Contains(landmark.scene)) return Status::Ok();
  return InvalidFrame(decision.scene, "landmark " + KeyText(landmark) + " of " + KeyText(object) +
                                         " is not a stored object founding a landmark");
}

// Every assignment in Decision order, but those of objects deleted since.
Status FrameInserter::InsertAssignments(const Decision& decision, const RecentlyDeleted& deleted) {
  const SceneId c = decision.scene.id;
  int position = 0;
  for (const auto& [object, landmark] : decision.landmark_of) {
    if (deleted.Contains(object.scene)) continue;
    if (Status s = CheckLandmark(decision, object, landmark, deleted); !s.ok()) return s;
    StatementUse insert(statements_->insert_assignment);
    insert.Bind(1, c.value)
        .Bind(2, position++)
        .Bind(3, object.scene.value)
        .Bind(4, object.index)
        .Bind(5, landmark.scene.value)
        .Bind(6, landmark.index);
    if (Status s = insert.Run(); !s.ok()) return s;
  }
  return Status::Ok();
}

// The loop's scene m is stored, with the robot and time the loop names, and
// has the objects its pairs name: a rebuild gives the loop back exactly.
Status FrameInserter::CheckLoopScene(const StoredScene& scene, const Loop& loop) {
  StatementUse other(statements_->loop_scene);
  Result<bool> row = other.Bind(1, loop.scene.value).Step();
  if (!row.ok()) return row.status();
  const std::string which = "loop to scene " + std::to_string(loop.scene.value) + ": ";
  if (!*row) return InvalidFrame(scene, which + "the scene is not stored");
  if (other.Text(0) != loop.robot.value || other.Double(1) != loop.capture_time) {
    return InvalidFrame(scene, which + "robot or capture time differ from the stored scene's");
  }
  for (const ObjectPair& pair : loop.pairs) {
    if (pair.other >= other.Int(2)) {
      return InvalidFrame(scene, which + "pair names object " + std::to_string(pair.other) + " of a scene of " +
                                std::to_string(other.Int(2)));
    }
  }
  return Status::Ok();
}

// A rehearsed frame (Decision::rehearsal): the scene it strengthens must be
// a stored scene of its robot; returns that scene's capture time.
Result<double> FrameInserter::Rehearse(const FrameRecord& frame, std::int64_t robot_row,
                                       const RecentlyDeleted& deleted) {
  const Decision& decision = frame.decision;
  const SceneId into = decision.rehearsal->into;
  if (deleted.Contains(into)) {
    return Status(StatusCode::kAborted, "the frame was rehearsed into scene " + std::to_string(into.value) +
                                            ", deleted since; send it again");
  }
  double into_capture_time = 0.0;
  {
    StatementUse update(statements_->rehearse_scene);
    Result<bool> row = update.Bind(1, into.value).Bind(2, robot_row).Bind(3, decision.scene.capture_time).Step();
    if (!row.ok()) return row.status();
    if (!*row) {
      return InvalidFrame(decision.scene, "rehearsed into scene " + std::to_string(into.value) +
                                             ", which is not a stored scene of robot " + decision.scene.robot.value);
    }
    into_capture_time = update.Double(0);
  }
  StatementUse insert(statements_->insert_rehearsal);
  insert.Bind(1, robot_row)
      .Bind(2, decision.scene.capture_time)
      .Bind(3, into.value)
      .Bind(4, frame.receive_time)
      .Bind(5, decision.rehearsal->overlap);
  if (Status s = insert.Run(); !s.ok()) {
    if (s.code() == StatusCode::kAlreadyExists) {
      return Status(StatusCode::kAlreadyExists, "a frame of robot " + decision.scene.robot.value +
                                                    " with this capture time is already rehearsed");
    }
    return s;
  }
  return into_capture_time;
}

// `query` is the scene that stands for the frame: its own, or the one it
// was rehearsed into (captured at query_capture_time).
Result<LoopRecord> FrameInserter::InsertLoop(const FrameRecord& frame, const Loop& loop, SceneId query,
                                             double query_capture_time) {
  const StoredScene& scene = frame.decision.scene;
  if (Status s = CheckLoopScene(scene, loop); !s.ok()) return s;
  LoopRecord record{0, query, scene.robot, query_capture_time, loop, frame.receive_time};
  {
    StatementUse insert(statements_->insert_loop);
    insert.Bind(1, query.value)
        .Bind(2, loop.scene.value)
        .Bind(3, loop.score)
        .Bind(4, loop.inliers)
        .Bind(5, frame.receive_time);
    if (Status s = insert.Run(); !s.ok()) return s;
    record.id = insert.LastInsertRowId();
  }
  for (std::size_t k = 0; k < loop.pairs.size(); ++k) {
    const ObjectPair& pair = loop.pairs[k];
    StatementUse insert(statements_->insert_pair);
    insert.Bind(1, record.id)
        .Bind(2, static_cast<int>(k))
        .Bind(3, pair.query)
        .Bind(4, pair.other)
        .Bind(5, pair.correspondences);
    if (Status s = insert.Run(); !s.ok()) return s;
  }
  return record;
}

Result<std::vector<LoopRecord>> FrameInserter::Insert(const FrameRecord& frame, const FrameLandmarks& landmarks,
                                                      DescriptorFile& descriptors, DescriptorSpace& space,
                                                      const RecentlyDeleted& deleted) {
  const Decision& decision = frame.decision;
  Result<std::int64_t> robot = RobotRow(decision.scene.robot);
  if (!robot.ok()) return robot.status();
  double query_capture_time = decision.scene.capture_time;
  if (decision.rehearsal) {
    Result<double> into_capture_time = Rehearse(frame, *robot, deleted);
    if (!into_capture_time.ok()) return into_capture_time.status();
    query_capture_time = *into_capture_time;
  } else {
    if (Status s = InsertScene(frame, *robot); !s.ok()) return s;
    if (Status s = InsertObjects(decision, landmarks, descriptors, space); !s.ok()) return s;
    if (Status s = Promote(decision, landmarks, deleted); !s.ok()) return s;
    if (Status s = InsertAssignments(decision, deleted); !s.ok()) return s;
  }
  std::vector<LoopRecord> loops;
  loops.reserve(decision.loops.size());
  for (const Loop& loop : decision.loops) {
    if (deleted.Contains(loop.scene)) continue;
    Result<LoopRecord> record = InsertLoop(frame, loop, decision.place(), query_capture_time);
    if (!record.ok()) return record.status();
    loops.push_back(std::move(*record));
  }
  return loops;
}

Status FrameInserter::SetDescriptorEnd(std::int64_t end) {
  StatementUse update(statements_->set_descriptor_end);
  if (Status s = update.Bind(1, end).Run(); !s.ok()) return s;
  if (update.Changes() != 1) return InternalError("the database names no descriptor file");
  return Status::Ok();
}

}  // namespace placerec::storage
