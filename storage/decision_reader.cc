#include "storage/decision_reader.h"

#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "storage/blob_codec.h"
#include "storage/descriptor_file.h"
#include "storage/schema.h"

namespace placerec::storage {
namespace {

Status Loss(SceneId scene, const std::string& what) {
  return Status(StatusCode::kDataLoss, "stored scene " + std::to_string(scene.value) + ": " + what);
}

// One ordered scan: a statement use and whether it stands on a row.
class Cursor {
 public:
  explicit Cursor(Statement& statement) : use_(statement) {}
  Status Next() {
    Result<bool> row = use_.Step();
    if (!row.ok()) return row.status();
    has_row_ = *row;
    return Status::Ok();
  }
  bool has_row() const { return has_row_; }
  const StatementUse& row() const { return use_; }

 private:
  StatementUse use_;
  bool has_row_ = false;
};

}  // namespace

struct DecisionReader::Statements {
  Statement descriptor_file;
  Statement robots;
  Statement scenes;
  Statement objects;
  Statement features;
  Statement assignments;
  Statement loops;
  Statement loop_pairs;
  Statement rehearsals;
};

// One pass over the tables, one scene at a time.
class DecisionReader::Scan {
 public:
  // `mapped`: the descriptor file's committed bytes; `in_place`: its rows
  // become views into it instead of copies.
  Scan(Statements& s, const ExternalDescriptorMemory& mapped, bool in_place)
      : statements_(s),
        mapped_(mapped),
        in_place_(in_place),
        scenes_(s.scenes),
        objects_(s.objects),
        features_(s.features),
        assignments_(s.assignments),
        loops_(s.loops) {}

  Status Run(const std::function<Status(Decision&&)>& visit) {
    if (Status s = ReadRobots(); !s.ok()) return s;
    for (Cursor* c : {&scenes_, &objects_, &features_, &assignments_, &loops_}) {
      if (Status s = c->Next(); !s.ok()) return s;
    }
    while (scenes_.has_row()) {
      Result<Decision> decision = ReadDecision();
      if (!decision.ok()) return decision.status();
      if (Status s = visit(std::move(*decision)); !s.ok()) return s;
      if (Status s = scenes_.Next(); !s.ok()) return s;
    }
    return CheckNoRowsBefore(SceneId{kMaxSceneId});
  }

 private:
  Status ReadRobots() {
    StatementUse use(statements_.robots);
    for (;;) {
      Result<bool> row = use.Step();
      if (!row.ok()) return row.status();
      if (!*row) return Status::Ok();
      robots_[use.Int64(0)] = RobotId{std::string(use.Text(1))};
    }
  }

  // Rows left behind a scene that is not stored (or beyond its objects):
  // every cursor must stand on a row of `scene` or later.
  Status CheckNoRowsBefore(SceneId scene) const {
    const std::pair<const Cursor*, SceneId (*)(const StatementUse&)> cursors[] = {
        {&objects_, [](const StatementUse& r) { return ObjectKeyOfRow(r.Int64(0)).scene; }},
        {&features_, [](const StatementUse& r) { return ObjectKeyOfRow(r.Int64(0)).scene; }},
        {&assignments_, [](const StatementUse& r) { return SceneId{r.Int64(0)}; }},
        {&loops_, [](const StatementUse& r) { return SceneId{r.Int64(1)}; }},
    };
    for (const auto& [cursor, scene_of] : cursors) {
      if (!cursor->has_row()) continue;
      const SceneId of = scene_of(cursor->row());
      if (of < scene) return Loss(of, "rows of a scene that is not stored, or beyond its objects");
    }
    return Status::Ok();
  }

  Result<Decision> ReadDecision() {
    const StatementUse& row = scenes_.row();
    Decision decision;
    StoredScene& scene = decision.scene;
    scene.id = SceneId{row.Int64(0)};
    const auto robot = robots_.find(row.Int64(1));
    if (robot == robots_.end()) return Loss(scene.id, "its robot is not stored");
    scene.robot = robot->second;
    scene.capture_time = row.Double(2);
    scene.image_size = cv::Size(row.Int(3), row.Int(4));
    scene.sift_total = row.Int(5);
    scene.weight = row.Int(7);
    scene.last_seen = row.Double(8);
    if (Status s = CheckNoRowsBefore(scene.id); !s.ok()) return s;
    if (Status s = ReadObjects(row.Int(6), scene); !s.ok()) return s;
    if (Status s = ReadAssignments(decision); !s.ok()) return s;
    if (Status s = ReadLoops(decision); !s.ok()) return s;
    return decision;
  }

  Status ReadObjects(int count, StoredScene& scene) {
    scene.objects.resize(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
      const std::int64_t id = ObjectRowId(ObjectKey{scene.id, i});
      if (!objects_.has_row() || objects_.row().Int64(0) != id) {
        return Loss(scene.id, "object " + std::to_string(i) + " is missing");
      }
      if (!features_.has_row() || features_.row().Int64(0) != id) {
        return Loss(scene.id, "the descriptors of object " + std::to_string(i) + " are missing");
      }
      const StatementUse& o = objects_.row();
      StoredObject& object = scene.objects[static_cast<std::size_t>(i)];
      object.bbox = cv::Rect(o.Int(1), o.Int(2), o.Int(3), o.Int(4));
      object.area = o.Double(5);
      object.saliency = o.Double(6);
      const int rows = o.Int(7);
      Result<cv::Mat> descriptors = Descriptors(features_.row(), rows);
      Result<std::vector<cv::Point2f>> keypoints = DecodeKeypoints(features_.row().Blob(2), rows);
      for (const Status* s : {&descriptors.status(), &keypoints.status()}) {
        if (!s->ok()) return Loss(scene.id, "object " + std::to_string(i) + ": " + s->message());
      }
      object.descriptors = std::move(*descriptors);
      object.keypoints = std::move(*keypoints);
      if (Status s = objects_.Next(); !s.ok()) return s;
      if (Status s = features_.Next(); !s.ok()) return s;
    }
    return Status::Ok();
  }

  // From the descriptor file (column 3: the offset), or from the blob for a
  // row written at schema version 1 (offset NULL).
  Result<cv::Mat> Descriptors(const StatementUse& features, int rows) const {
    if (features.IsNull(3)) return DecodeDescriptors(features.Blob(1), rows);
    const std::int64_t offset = features.Int64(3);
    const std::int64_t bytes = std::int64_t{rows} * kDescriptorBytes;
    if (offset < kDescriptorFileHeaderBytes || offset % kDescriptorBytes != 0 ||
        offset + bytes > static_cast<std::int64_t>(mapped_.bytes)) {
      return Status(StatusCode::kDataLoss, "descriptor offset " + std::to_string(offset) + " (" +
                                               std::to_string(rows) + " rows) lies outside the committed " +
                                               std::to_string(mapped_.bytes) + " bytes of the descriptor file");
    }
    if (rows == 0) return cv::Mat();
    // The mapping is read-only; the place database only ever reads stored descriptors.
    cv::Mat view(rows, kDescriptorBytes, CV_8U, const_cast<unsigned char*>(mapped_.data + offset));
    return in_place_ ? view : view.clone();
  }

  // landmark_of in Decision order; index_object and promoted follow from it
  // (frame_validation.h: one entry per index object, one per promotion).
  Status ReadAssignments(Decision& decision) {
    const SceneId c = decision.scene.id;
    decision.index_object.assign(decision.scene.objects.size(), false);
    while (assignments_.has_row() && assignments_.row().Int64(0) == c.value) {
      const StatementUse& a = assignments_.row();
      const ObjectKey object{SceneId{a.Int64(1)}, a.Int(2)};
      const LandmarkId landmark{SceneId{a.Int64(3)}, a.Int(4)};
      decision.landmark_of.emplace_back(object, landmark);
      if (object.scene == c) {
        if (object.index < 0 || object.index >= static_cast<int>(decision.index_object.size())) {
          return Loss(c, "a landmark assignment names object " + std::to_string(object.index));
        }
        decision.index_object[static_cast<std::size_t>(object.index)] = true;
      } else {
        decision.promoted.push_back(object);
      }
      if (Status s = assignments_.Next(); !s.ok()) return s;
    }
    return Status::Ok();
  }

  Status ReadLoops(Decision& decision) {
    while (loops_.has_row() && loops_.row().Int64(1) == decision.scene.id.value) {
      const StatementUse& l = loops_.row();
      Loop& loop = decision.loops.emplace_back();
      loop.scene = SceneId{l.Int64(2)};
      loop.robot = RobotId{std::string(l.Text(3))};
      loop.capture_time = l.Double(4);
      loop.score = l.Double(5);
      loop.inliers = l.Int(6);
      if (Status s = ReadPairs(l.Int64(0), loop.pairs); !s.ok()) return s;
      if (Status s = loops_.Next(); !s.ok()) return s;
    }
    return Status::Ok();
  }

  Status ReadPairs(std::int64_t loop_id, std::vector<ObjectPair>& pairs) {
    StatementUse use(statements_.loop_pairs);
    use.Bind(1, loop_id);
    for (;;) {
      Result<bool> row = use.Step();
      if (!row.ok()) return row.status();
      if (!*row) return Status::Ok();
      pairs.push_back(ObjectPair{use.Int(0), use.Int(1), use.Int(2)});
    }
  }

  Statements& statements_;
  const ExternalDescriptorMemory& mapped_;
  const bool in_place_;
  std::unordered_map<std::int64_t, RobotId> robots_;
  Cursor scenes_;
  Cursor objects_;
  Cursor features_;
  Cursor assignments_;
  Cursor loops_;
};

DecisionReader::DecisionReader(Connection& connection, std::unique_ptr<Statements> statements)
    : connection_(&connection),
      descriptor_path_(DescriptorFilePath(connection.path())),
      statements_(std::move(statements)) {}
DecisionReader::DecisionReader(DecisionReader&&) noexcept = default;
DecisionReader& DecisionReader::operator=(DecisionReader&&) noexcept = default;
DecisionReader::~DecisionReader() = default;

Result<DecisionReader> DecisionReader::Prepare(Connection& connection) {
  const char* const sql[] = {
      "SELECT end_offset FROM descriptor_file WHERE id = 1",
      "SELECT id, name FROM robots",
      "SELECT id, robot_id, capture_time, width, height, sift_total, object_count, weight, "
      "coalesce(last_seen, capture_time) FROM scenes ORDER BY id",
      "SELECT id, bbox_x, bbox_y, bbox_width, bbox_height, area, saliency, sift_count FROM objects ORDER BY id",
      "SELECT object_id, descriptors, keypoints, descriptor_offset FROM object_features ORDER BY object_id",
      "SELECT decision_scene, object_scene, object_index, landmark_scene, landmark_index FROM landmark_assignments "
      "ORDER BY decision_scene, position",
      "SELECT l.id, l.query_scene, l.other_scene, r.name, s.capture_time, l.score, l.inliers FROM loops l "
      "JOIN scenes s ON s.id = l.other_scene JOIN robots r ON r.id = s.robot_id ORDER BY l.query_scene, l.id",
      "SELECT query_index, other_index, correspondences FROM loop_pairs WHERE loop_id = ?1 ORDER BY position",
      "SELECT r.name, h.capture_time, h.scene_id FROM rehearsals h JOIN robots r ON r.id = h.robot_id "
      "ORDER BY h.robot_id, h.capture_time",
  };
  Result<std::vector<Statement>> prepared = PrepareAll(connection, sql);
  if (!prepared.ok()) return prepared.status();
  std::vector<Statement>& s = *prepared;
  return DecisionReader(connection, std::make_unique<Statements>(Statements{
                                        std::move(s[0]), std::move(s[1]), std::move(s[2]), std::move(s[3]),
                                        std::move(s[4]), std::move(s[5]), std::move(s[6]), std::move(s[7]),
                                        std::move(s[8])}));
}

// The committed end as this snapshot sees it (the header alone when the
// database names no file yet: nothing can point into one).
Result<std::int64_t> DecisionReader::CommittedDescriptorEnd() {
  StatementUse use(statements_->descriptor_file);
  Result<bool> row = use.Step();
  if (!row.ok()) return row.status();
  return *row ? use.Int64(0) : kDescriptorFileHeaderBytes;
}

Status DecisionReader::ForEach(const std::function<Status(Decision&&)>& visit,
                               const std::function<void(ExternalDescriptorMemory)>& adopt) {
  Result<Transaction> snapshot = Transaction::Begin(*connection_, TransactionKind::kDeferred);
  if (!snapshot.ok()) return snapshot.status();
  Result<std::int64_t> end = CommittedDescriptorEnd();
  if (!end.ok()) return end.status();
  Result<ExternalDescriptorMemory> mapped = MapDescriptorFile(descriptor_path_, *end);
  if (!mapped.ok()) return mapped.status();
  if (adopt) adopt(*mapped);
  {
    Scan scan(*statements_, *mapped, static_cast<bool>(adopt));
    if (Status s = scan.Run(visit); !s.ok()) return s;
  }
  // The scan read the file in order; the queries that follow read it at random.
  if (adopt) AdviseRandomReads(*mapped);
  return snapshot->Commit();
}

Status DecisionReader::ForEachRehearsal(const std::function<Status(const RehearsalRecord&)>& visit) {
  StatementUse use(statements_->rehearsals);
  for (;;) {
    Result<bool> row = use.Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status::Ok();
    const RehearsalRecord record{RobotId{std::string(use.Text(0))}, use.Double(1), SceneId{use.Int64(2)}};
    if (Status s = visit(record); !s.ok()) return s;
  }
}

}  // namespace placerec::storage
