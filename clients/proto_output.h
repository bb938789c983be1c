// The CLI's JSON and text forms of the wire messages, in one place so every
// subcommand prints a loop, a scene or the stats the same way. JSON keys are
// the proto field names; times stay integer microseconds (capture_time_us).
//
//   JsonWriter json;
//   WriteLoopEvent(json, event);          // one JSON object
//   std::cout << DescribeLoopEvent(event) << "\n";
//
// Thread-safe (pure functions).
#pragma once

#include <string>

#include "clients/json_writer.h"
#include "placerec/v1/placerec.pb.h"

namespace placerec::cli {

void WriteLoopMatch(JsonWriter& json, const placerec::v1::LoopMatch& loop);
void WriteLoopEvent(JsonWriter& json, const placerec::v1::LoopEvent& event);
void WriteCounts(JsonWriter& json, const placerec::v1::FrameCounts& counts);
void WriteTimings(JsonWriter& json, const placerec::v1::StageTimings& timings);
// Everything but the thumbnail bytes (their size is given instead).
void WriteScene(JsonWriter& json, const placerec::v1::GetSceneResponse& scene);
void WriteStats(JsonWriter& json, const placerec::v1::GetStatsResponse& stats);

// "scene 2 (r1, 2026-12-15T10:00:20.000Z) score 0.31, 3 objects, 57 inliers"
std::string DescribeLoopMatch(const placerec::v1::LoopMatch& loop);
// "loop 7: scene 29 (r1, ...) -> scene 2 (r1, ...) score 0.31, 3 objects, 57 inliers"
std::string DescribeLoopEvent(const placerec::v1::LoopEvent& event);

}  // namespace placerec::cli
