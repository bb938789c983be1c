// The web view's JSON, in one place (as convert.h is for the wire): core
// and storage values become the objects the page reads, and a Status
// becomes an HTTP status with a short message. Field names are those of
// the placerec.v1 messages and of `placerec ... --json` (snake_case, times
// in microseconds since the epoch).
//
// Thread-safe (pure functions).
#pragma once

#include <string>
#include <vector>

#include "core/status.h"
#include "server/server_stats.h"
#include "storage/store.h"

namespace placerec::server {

// {"scenes", "objects", "index_objects", "descriptors", "robots", "loops",
//  "landmarks", "index_memory_bytes", "database_bytes", "uptime_s",
//  "frames_in_flight", "worker_threads", "version"}
std::string StatsJson(const ServerStats& stats);

// {"robots": [{"robot_id", "frames", "last_capture_time_us", "loops"}]}
std::string RobotsJson(const std::vector<RobotSummary>& robots);

// {"loops": [LoopEvent]}, a LoopEvent as `placerec loops --json` prints it:
// {"loop_id", "scene_id", "robot_id", "capture_time_us", "found_time_us",
//  "matched": {"scene_id", "robot_id", "capture_time_us", "score", "inliers",
//              "loop_id", "matches": [{"query_object", "matched_object", "correspondences"}]}}
std::string LoopsJson(const std::vector<LoopRecord>& loops);

// {"scene_id", "robot_id", "capture_time_us", "receive_time_us", "width",
//  "height", "sift_keypoints", "stored_descriptors", "has_thumbnail",
//  "objects": [{"index", "box": {"x", "y", "width", "height"}, "area",
//  "saliency", "sift_count", "index_object", "landmark_scene_id",
//  "landmark_object"}], "loops": [LoopEvent]}. Boxes are in full-resolution
// pixels of width x height.
std::string SceneJson(const SceneDetails& scene, const std::vector<LoopRecord>& loops);

// {"error": {"code": "NOT_FOUND", "message": ...}}, the message cut to 300 characters.
std::string ErrorJson(const Status& status);

// 400 bad request, 401, 403, 404, 429 (a full queue), 503 (shutting down),
// 500 otherwise; 200 for OK.
int HttpStatusOf(StatusCode code);

}  // namespace placerec::server
