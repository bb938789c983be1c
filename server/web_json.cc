#include "server/web_json.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <utility>

#include "server/convert.h"

namespace placerec::server {
namespace {

using google::protobuf::ListValue;
using google::protobuf::Struct;
using google::protobuf::Value;

constexpr std::size_t kMaxErrorMessage = 300;

// One key of a JSON object being built.
class Fields {
 public:
  explicit Fields(Struct& object) : object_(object) {}
  Fields& Number(const std::string& key, double value) {
    Field(key).set_number_value(value);
    return *this;
  }
  Fields& Text(const std::string& key, std::string value) {
    Field(key).set_string_value(std::move(value));
    return *this;
  }
  Fields& Flag(const std::string& key, bool value) {
    Field(key).set_bool_value(value);
    return *this;
  }
  Struct& Object(const std::string& key) { return *Field(key).mutable_struct_value(); }
  ListValue& List(const std::string& key) { return *Field(key).mutable_list_value(); }

 private:
  Value& Field(const std::string& key) { return (*object_.mutable_fields())[key]; }
  Struct& object_;
};

Struct& Append(ListValue& list) { return *list.add_values()->mutable_struct_value(); }

// A Struct holds nothing JSON cannot print (its numbers are finite here).
std::string Print(const Struct& object) {
  std::string out;
  if (!google::protobuf::util::MessageToJsonString(object, &out).ok()) return "{}";
  return out;
}

void AddLoop(const LoopRecord& record, Struct& out) {
  Fields(out)
      .Number("loop_id", static_cast<double>(record.id))
      .Number("scene_id", static_cast<double>(record.query_scene.value))
      .Text("robot_id", record.query_robot.value)
      .Number("capture_time_us", static_cast<double>(ToMicros(record.query_capture_time)))
      .Number("found_time_us", static_cast<double>(ToMicros(record.found_time)));
  const Loop& loop = record.loop;
  Fields matched(Fields(out).Object("matched"));
  matched.Number("scene_id", static_cast<double>(loop.scene.value))
      .Text("robot_id", loop.robot.value)
      .Number("capture_time_us", static_cast<double>(ToMicros(loop.capture_time)))
      .Number("score", loop.score)
      .Number("inliers", loop.inliers)
      .Number("loop_id", static_cast<double>(record.id));
  ListValue& matches = matched.List("matches");
  for (const ObjectPair& pair : loop.pairs) {
    Fields(Append(matches))
        .Number("query_object", pair.query)
        .Number("matched_object", pair.other)
        .Number("correspondences", pair.correspondences);
  }
}

void AddLoops(const std::vector<LoopRecord>& loops, ListValue& out) {
  for (const LoopRecord& loop : loops) AddLoop(loop, Append(out));
}

void AddObject(const ObjectSummary& o, Struct& out) {
  Fields fields(out);
  fields.Number("index", o.index);
  Fields(fields.Object("box"))
      .Number("x", o.bbox.x)
      .Number("y", o.bbox.y)
      .Number("width", o.bbox.width)
      .Number("height", o.bbox.height);
  fields.Number("area", o.area)
      .Number("saliency", o.saliency)
      .Number("sift_count", o.sift_count)
      .Flag("index_object", o.index_object)
      .Number("landmark_scene_id", o.landmark ? static_cast<double>(o.landmark->scene.value) : 0.0)
      .Number("landmark_object", o.landmark ? o.landmark->index : 0);
}

}  // namespace

std::string StatsJson(const ServerStats& stats) {
  Struct out;
  Fields(out)
      .Number("scenes", static_cast<double>(stats.counts.scenes))
      .Number("objects", static_cast<double>(stats.counts.objects))
      .Number("index_objects", static_cast<double>(stats.counts.index_objects))
      .Number("descriptors", static_cast<double>(stats.counts.descriptors))
      .Number("robots", static_cast<double>(stats.counts.robots))
      .Number("loops", static_cast<double>(stats.counts.loops))
      .Number("landmarks", static_cast<double>(stats.index.landmarks))
      .Number("index_memory_bytes", static_cast<double>(stats.index.memory_bytes))
      .Number("database_bytes", static_cast<double>(stats.database_bytes()))
      .Number("uptime_s", stats.uptime_s)
      .Number("frames_in_flight", stats.frames_in_flight)
      .Number("worker_threads", stats.worker_threads)
      .Text("version", PLACEREC_VERSION);
  return Print(out);
}

std::string RobotsJson(const std::vector<RobotSummary>& robots) {
  Struct out;
  ListValue& list = Fields(out).List("robots");
  for (const RobotSummary& robot : robots) {
    Fields(Append(list))
        .Text("robot_id", robot.robot.value)
        .Number("frames", static_cast<double>(robot.scenes))
        .Number("last_capture_time_us", static_cast<double>(ToMicros(robot.last_capture_time)))
        .Number("loops", static_cast<double>(robot.loops));
  }
  return Print(out);
}

std::string LoopsJson(const std::vector<LoopRecord>& loops) {
  Struct out;
  AddLoops(loops, Fields(out).List("loops"));
  return Print(out);
}

std::string SceneJson(const SceneDetails& scene, const std::vector<LoopRecord>& loops) {
  const SceneSummary& s = scene.summary;
  Struct out;
  Fields fields(out);
  fields.Number("scene_id", static_cast<double>(s.id.value))
      .Text("robot_id", s.robot.value)
      .Number("capture_time_us", static_cast<double>(ToMicros(s.capture_time)))
      .Number("receive_time_us", static_cast<double>(ToMicros(s.receive_time)))
      .Number("width", s.image_size.width)
      .Number("height", s.image_size.height)
      .Number("sift_keypoints", s.sift_total)
      .Number("stored_descriptors", s.stored_descriptors)
      .Flag("has_thumbnail", !scene.thumbnail_jpeg.empty());
  ListValue& objects = fields.List("objects");
  for (const ObjectSummary& object : scene.objects) AddObject(object, Append(objects));
  AddLoops(loops, fields.List("loops"));
  return Print(out);
}

std::string ErrorJson(const Status& status) {
  std::string message = status.message();
  if (message.size() > kMaxErrorMessage) message.resize(kMaxErrorMessage);
  Struct out;
  Fields(Fields(out).Object("error")).Text("code", StatusCodeName(status.code())).Text("message", std::move(message));
  return Print(out);
}

int HttpStatusOf(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return 200;
    case StatusCode::kInvalidArgument:
    case StatusCode::kOutOfRange: return 400;
    case StatusCode::kUnauthenticated: return 401;
    case StatusCode::kPermissionDenied: return 403;
    case StatusCode::kNotFound: return 404;
    case StatusCode::kResourceExhausted: return 429;
    case StatusCode::kUnavailable: return 503;
    default: return 500;
  }
}

}  // namespace placerec::server
