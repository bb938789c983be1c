// The one place where core and storage values become wire messages and
// back (style.md: "convert, in one conversion file"), and where a core
// Status becomes a grpc::Status.
//
// Thread-safe (pure functions).
#pragma once

#include <cstdint>

#include <grpcpp/support/status.h>

#include "core/status.h"
#include "placerec/v1/placerec.pb.h"
#include "server/frame_processor.h"
#include "server/server_stats.h"
#include "storage/store.h"

namespace placerec::server {

// Seconds (double) <-> microseconds (int64) on the wire.
std::int64_t ToMicros(double seconds);
double ToSeconds(std::int64_t micros);

// The same code, the message bounded in length (a client sees at most ~1 KB).
grpc::Status ToGrpcStatus(const Status& status);

void ToProto(const Loop& loop, std::int64_t loop_id, v1::LoopMatch* out);
void ToProto(const LoopRecord& record, v1::LoopEvent* out);
void ToProto(const FrameCounts& counts, v1::FrameCounts* out);
void ToProto(const FrameTimings& timings, v1::StageTimings* out);
void ToProto(const FrameOutcome& outcome, v1::SubmitImageResponse* out);
void ToProto(const QueryOutcome& outcome, v1::QueryPlaceResponse* out);
void ToProto(const SceneDetails& scene, bool include_thumbnail, v1::GetSceneResponse* out);
// The figures only; the limits and the version are the handler's.
void ToProto(const ServerStats& stats, v1::GetStatsResponse* out);
SceneSelection ToSceneSelection(const v1::ForgetScenesRequest& request);  // validated first
void ToProto(const ScenesDeleted& deleted, v1::ForgetScenesResponse* out);

// An extraction as the Extractor's answer: the frame's keypoint positions,
// descriptors as bytes (core's own conversion, exact for SIFT), regions
// without their superpixels, salient objects by index (their keypoints are
// the frame's marked with it), timings, thumbnail. The label maps and
// contours, which only the offline overlay draws, are not sent.
void ToProto(const Extraction& extraction, v1::DescribeResponse* out);

// The bounds an extractor's answer is checked against.
struct DescriptionLimits {
  int max_side = 1024;                   // the frame as analysed (PipelineOptions::max_analysis_side)
  std::int64_t max_pixels = 524'288;     // (PipelineOptions::max_analysis_pixels)
  const ThumbnailOptions* thumbnail = nullptr;  // the thumbnail asked for; null: none may come
};

// An extractor's answer back as an extraction, checked like untrusted
// input: the wire's parallel arrays first, then ValidateSceneDescription,
// and a thumbnail only as asked for (a JPEG within its side and bytes).
// InvalidArgument naming what is wrong; nothing is built from a bad answer.
Result<Extraction> FromProto(const v1::DescribeResponse& response, const DescriptionLimits& limits);

// A ListLoops request as a store filter (after_id from the page token).
LoopFilter ToLoopFilter(const v1::ListLoopsRequest& request, std::int64_t after_id);

}  // namespace placerec::server
