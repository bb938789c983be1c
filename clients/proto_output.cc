#include "clients/proto_output.h"

#include <cstdio>

#include "clients/grpc_client.h"
#include "clients/time_text.h"

namespace placerec::cli {
namespace {

void WriteBox(JsonWriter& json, const placerec::v1::Box& box) {
  json.BeginObject();
  json.Key("x").Integer(box.x()).Key("y").Integer(box.y());
  json.Key("width").Integer(box.width()).Key("height").Integer(box.height());
  json.EndObject();
}

void WriteObject(JsonWriter& json, const placerec::v1::SceneObject& object) {
  json.BeginObject();
  json.Key("index").Integer(object.index());
  json.Key("box");
  WriteBox(json, object.box());
  json.Key("area").Number(object.area()).Key("saliency").Number(object.saliency());
  json.Key("sift_count").Integer(object.sift_count());
  json.Key("index_object").Bool(object.index_object());
  json.Key("landmark_scene_id").Integer(object.landmark_scene_id());
  json.Key("landmark_object").Integer(object.landmark_object());
  json.EndObject();
}

void WriteLimits(JsonWriter& json, const placerec::v1::Limits& limits) {
  json.BeginObject();
  json.Key("max_message_bytes").Integer(limits.max_message_bytes());
  json.Key("max_image_side").Integer(limits.max_image_side());
  json.Key("max_image_pixels").Integer(limits.max_image_pixels());
  json.Key("max_full_decode_pixels").Integer(limits.max_full_decode_pixels());
  json.EndObject();
}

std::string SceneLabel(long long scene_id, const std::string& robot, long long capture_time_us) {
  return "scene " + std::to_string(scene_id) + " (" + SanitizeForTerminal(robot, 64) + ", " +
         FormatTimeUs(capture_time_us) + ")";
}

}  // namespace

void WriteLoopMatch(JsonWriter& json, const placerec::v1::LoopMatch& loop) {
  json.BeginObject();
  json.Key("scene_id").Integer(loop.scene_id());
  json.Key("robot_id").String(loop.robot_id());
  json.Key("capture_time_us").Integer(loop.capture_time_us());
  json.Key("score").Number(loop.score());
  json.Key("inliers").Integer(loop.inliers());
  json.Key("loop_id").Integer(loop.loop_id());
  json.Key("matches").BeginArray();
  for (const placerec::v1::ObjectMatch& match : loop.matches()) {
    json.BeginObject();
    json.Key("query_object").Integer(match.query_object());
    json.Key("matched_object").Integer(match.matched_object());
    json.Key("correspondences").Integer(match.correspondences());
    json.EndObject();
  }
  json.EndArray();
  json.EndObject();
}

void WriteLoopEvent(JsonWriter& json, const placerec::v1::LoopEvent& event) {
  json.BeginObject();
  json.Key("loop_id").Integer(event.loop_id());
  json.Key("scene_id").Integer(event.scene_id());
  json.Key("robot_id").String(event.robot_id());
  json.Key("capture_time_us").Integer(event.capture_time_us());
  json.Key("found_time_us").Integer(event.found_time_us());
  json.Key("matched");
  WriteLoopMatch(json, event.matched());
  json.EndObject();
}

void WriteCounts(JsonWriter& json, const placerec::v1::FrameCounts& counts) {
  json.BeginObject();
  json.Key("sift_keypoints").Integer(counts.sift_keypoints());
  json.Key("regions").Integer(counts.regions());
  json.Key("salient_objects").Integer(counts.salient_objects());
  json.Key("stored_descriptors").Integer(counts.stored_descriptors());
  json.Key("index_objects").Integer(counts.index_objects());
  json.EndObject();
}

void WriteTimings(JsonWriter& json, const placerec::v1::StageTimings& t) {
  json.BeginObject();
  json.Key("decode").Number(t.decode_ms()).Key("sift").Number(t.sift_ms());
  json.Key("superpixels").Number(t.superpixels_ms()).Key("graph").Number(t.graph_ms());
  json.Key("sky_ground").Number(t.sky_ground_ms()).Key("jigsaw").Number(t.jigsaw_ms());
  json.Key("saliency").Number(t.saliency_ms()).Key("decide").Number(t.decide_ms());
  json.Key("store").Number(t.store_ms()).Key("queue").Number(t.queue_ms());
  json.Key("total").Number(t.total_ms());
  json.EndObject();
}

void WriteScene(JsonWriter& json, const placerec::v1::GetSceneResponse& scene) {
  json.BeginObject();
  json.Key("scene_id").Integer(scene.scene_id());
  json.Key("robot_id").String(scene.robot_id());
  json.Key("capture_time_us").Integer(scene.capture_time_us());
  json.Key("receive_time_us").Integer(scene.receive_time_us());
  json.Key("width").Integer(scene.width()).Key("height").Integer(scene.height());
  json.Key("sift_keypoints").Integer(scene.sift_keypoints());
  json.Key("stored_descriptors").Integer(scene.stored_descriptors());
  json.Key("weight").Integer(scene.weight()).Key("last_seen_us").Integer(scene.last_seen_us());
  json.Key("thumbnail_bytes").Integer(static_cast<long long>(scene.thumbnail_jpeg().size()));
  json.Key("objects").BeginArray();
  for (const placerec::v1::SceneObject& object : scene.objects()) WriteObject(json, object);
  json.EndArray();
  json.EndObject();
}

void WriteStats(JsonWriter& json, const placerec::v1::GetStatsResponse& stats) {
  json.BeginObject();
  json.Key("map_id").String(stats.map_id());
  json.Key("scenes").Integer(stats.scenes()).Key("rehearsed_frames").Integer(stats.rehearsed_frames());
  json.Key("objects").Integer(stats.objects());
  json.Key("index_objects").Integer(stats.index_objects());
  json.Key("descriptors").Integer(stats.descriptors());
  json.Key("robots").Integer(stats.robots()).Key("loops").Integer(stats.loops());
  json.Key("landmarks").Integer(stats.landmarks());
  json.Key("index_memory_bytes").Integer(stats.index_memory_bytes());
  json.Key("database_bytes").Integer(stats.database_bytes());
  json.Key("sqlite_memory_bytes").Integer(stats.sqlite_memory_bytes());
  json.Key("uptime_s").Number(stats.uptime_s());
  json.Key("queued_frames").Integer(stats.queued_frames());
  json.Key("worker_threads").Integer(stats.worker_threads());
  json.Key("limits");
  WriteLimits(json, stats.limits());
  const placerec::v1::Retention& r = stats.retention();
  json.Key("retention").BeginObject();
  json.Key("max_scenes").Integer(r.max_scenes()).Key("max_index_bytes").Integer(r.max_index_bytes());
  json.Key("evicted_scenes").Integer(r.evicted_scenes()).Key("evictions").Integer(r.evictions());
  json.Key("forgotten_scenes").Integer(r.forgotten_scenes()).Key("deleted_loops").Integer(r.deleted_loops());
  json.Key("descriptor_free_bytes").Integer(r.descriptor_free_bytes());
  json.EndObject();
  json.Key("version").String(stats.version());
  json.EndObject();
}

std::string DescribeLoopMatch(const placerec::v1::LoopMatch& loop) {
  char score[64];
  std::snprintf(score, sizeof score, " score %.2f, %d objects", loop.score(), loop.matches_size());
  std::string text = SceneLabel(loop.scene_id(), loop.robot_id(), loop.capture_time_us()) + score;
  if (loop.inliers() >= 0) text += ", " + std::to_string(loop.inliers()) + " inliers";
  return text;
}

std::string DescribeLoopEvent(const placerec::v1::LoopEvent& event) {
  return "loop " + std::to_string(event.loop_id()) + ": " +
         SceneLabel(event.scene_id(), event.robot_id(), event.capture_time_us()) + " -> " +
         DescribeLoopMatch(event.matched());
}

}  // namespace placerec::cli
