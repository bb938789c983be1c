#include "server/service.h"

#include <spdlog/spdlog.h>

#include "server/convert.h"
#include "server/server_stats.h"
#include "server/stream_frames_reactor.h"
#include "server/watch_loops_reactor.h"

namespace placerec::server {
namespace {

constexpr int kDefaultQueryResults = 10;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Finishes a unary call and records it.
void FinishUnary(const ServiceContext& context, grpc::ServerUnaryReactor* reactor, const char* method,
                 Clock::time_point start, const grpc::Status& status) {
  context.metrics.RecordRequest(method, status.error_code(), SecondsSince(start));
  reactor->Finish(status);
}

// Validation failed: log, record, finish.
grpc::ServerUnaryReactor* Reject(const ServiceContext& context, grpc::CallbackServerContext* call, const char* method,
                                 Clock::time_point start, const Status& status) {
  LogRejected(method, call, status);
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  FinishUnary(context, reactor, method, start, ToGrpcStatus(status));
  return reactor;
}

}  // namespace

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::int64_t WallMicros() { return ToMicros(WallSeconds()); }

Clock::time_point SteadyDeadline(std::chrono::system_clock::time_point deadline) {
  if (deadline == std::chrono::system_clock::time_point::max()) return Clock::time_point::max();
  const auto remaining = deadline - std::chrono::system_clock::now();
  if (remaining > std::chrono::hours(24 * 365)) return Clock::time_point::max();
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(remaining);
}

void LogRejected(std::string_view method, grpc::CallbackServerContext* call, const Status& status) {
  spdlog::warn("{} from {} refused: {}", method, call->peer(), status.ToString());
}

FrameRequest ToFrameRequest(const v1::SubmitImageRequest& request, grpc::CallbackServerContext* call,
                            std::function<bool()> cancelled) {
  FrameRequest frame;
  frame.robot = RobotId{request.robot_id()};
  frame.capture_time = ToSeconds(request.capture_time_us());
  frame.receive_time = WallSeconds();
  frame.image = request.image();
  frame.caller.deadline = SteadyDeadline(call->deadline());
  frame.caller.cancelled = std::move(cancelled);
  return frame;
}

void RecordFrameOutcome(ServiceContext& context, const RobotId& robot, const Result<FrameOutcome>& outcome) {
  context.metrics.RecordQueueDepth(context.processor.in_flight());
  if (!outcome.ok()) {
    spdlog::warn("frame of robot {} failed: {}", robot.value, outcome.status().ToString());
    return;
  }
  context.metrics.RecordFrame(outcome->timings);
  spdlog::debug("frame of robot {}: scene {} {} ({} salient objects, {} index objects, {:.0f} ms)", robot.value,
                outcome->scene.value, outcome->loops.empty() ? "new place" : "loop", outcome->counts.salient_objects,
                outcome->counts.index_objects, outcome->timings.total_ms);
  for (const LoopRecord& loop : outcome->loops) {
    spdlog::info("loop {}: scene {} of robot {} is the place of scene {} of robot {} (score {:.2f}, {} objects, {} inliers)",
                 loop.id, loop.query_scene.value, loop.query_robot.value, loop.loop.scene.value,
                 loop.loop.robot.value, loop.loop.score, loop.loop.pairs.size(), loop.loop.inliers);
  }
}

grpc::ServerUnaryReactor* PlaceRecognitionService::SubmitImage(grpc::CallbackServerContext* call,
                                                               const v1::SubmitImageRequest* request,
                                                               v1::SubmitImageResponse* response) {
  const Clock::time_point start = Clock::now();
  const Result<ServiceContext*> map =
      maps_.Authorize(*call, Rpc::kSubmitImage, request->map_id(), request->robot_id());
  if (!map.ok()) return Reject(maps_.shared(), call, "SubmitImage", start, map.status());
  ServiceContext& context = **map;
  if (Status s = ValidateSubmit(*request, context.limits, WallMicros()); !s.ok()) {
    return Reject(context, call, "SubmitImage", start, s);
  }
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  const RobotId robot{request->robot_id()};
  std::string frame_id = request->frame_id();
  FrameRequest frame = ToFrameRequest(*request, call, [call] { return call->IsCancelled(); });
  const Status admitted = context.processor.SubmitFrame(
      std::move(frame), [&context, reactor, response, robot, frame_id, start](Result<FrameOutcome> outcome) {
        RecordFrameOutcome(context, robot, outcome);
        if (outcome.ok()) {
          ToProto(*outcome, response);
          response->set_frame_id(frame_id);
        }
        FinishUnary(context, reactor, "SubmitImage", start, ToGrpcStatus(outcome.status()));
      });
  if (!admitted.ok()) {
    LogRejected("SubmitImage", call, admitted);
    FinishUnary(context, reactor, "SubmitImage", start, ToGrpcStatus(admitted));
  }
  return reactor;
}

grpc::ServerBidiReactor<v1::SubmitImageRequest, v1::FrameResult>* PlaceRecognitionService::StreamFrames(
    grpc::CallbackServerContext* call) {
  return StartStreamFrames(maps_, call);
}

grpc::ServerUnaryReactor* PlaceRecognitionService::QueryPlace(grpc::CallbackServerContext* call,
                                                              const v1::QueryPlaceRequest* request,
                                                              v1::QueryPlaceResponse* response) {
  const Clock::time_point start = Clock::now();
  const Result<ServiceContext*> map = maps_.Authorize(*call, Rpc::kQueryPlace, request->map_id());
  if (!map.ok()) return Reject(maps_.shared(), call, "QueryPlace", start, map.status());
  ServiceContext& context = **map;
  if (Status s = ValidateQuery(*request, context.limits); !s.ok()) {
    return Reject(context, call, "QueryPlace", start, s);
  }
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  QueryRequest query;
  query.image = request->image();
  query.max_results = request->max_results() > 0 ? request->max_results() : kDefaultQueryResults;
  query.caller.deadline = SteadyDeadline(call->deadline());
  query.caller.cancelled = [call] { return call->IsCancelled(); };
  const Status admitted = context.processor.SubmitQuery(
      std::move(query), [&context, reactor, response, start](Result<QueryOutcome> outcome) {
        if (outcome.ok()) ToProto(*outcome, response);
        FinishUnary(context, reactor, "QueryPlace", start, ToGrpcStatus(outcome.status()));
      });
  if (!admitted.ok()) {
    LogRejected("QueryPlace", call, admitted);
    FinishUnary(context, reactor, "QueryPlace", start, ToGrpcStatus(admitted));
  }
  return reactor;
}

grpc::ServerUnaryReactor* PlaceRecognitionService::ListLoops(grpc::CallbackServerContext* call,
                                                             const v1::ListLoopsRequest* request,
                                                             v1::ListLoopsResponse* response) {
  const Clock::time_point start = Clock::now();
  const Result<ServiceContext*> map = maps_.Authorize(*call, Rpc::kListLoops, request->map_id());
  if (!map.ok()) return Reject(maps_.shared(), call, "ListLoops", start, map.status());
  ServiceContext& context = **map;
  if (Status s = ValidateListLoops(*request); !s.ok()) return Reject(context, call, "ListLoops", start, s);
  const Result<std::int64_t> after = ParsePageToken(request->page_token());
  if (!after.ok()) return Reject(context, call, "ListLoops", start, after.status());
  LoopFilter filter = ToLoopFilter(*request, *after);
  const int page_size = filter.limit;
  ++filter.limit;  // one more tells whether another page follows
  Result<std::vector<LoopRecord>> loops = context.store.ListLoops(filter);
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  if (loops.ok()) {
    const bool more = static_cast<int>(loops->size()) > page_size;
    if (more) loops->resize(static_cast<std::size_t>(page_size));
    for (const LoopRecord& loop : *loops) ToProto(loop, response->add_loops());
    if (more) response->set_next_page_token(std::to_string(loops->back().id));
  }
  FinishUnary(context, reactor, "ListLoops", start, ToGrpcStatus(loops.status()));
  return reactor;
}

grpc::ServerWriteReactor<v1::LoopEvent>* PlaceRecognitionService::WatchLoops(grpc::CallbackServerContext* call,
                                                                             const v1::WatchLoopsRequest* request) {
  return StartWatchLoops(maps_, call, *request);
}

grpc::ServerUnaryReactor* PlaceRecognitionService::GetScene(grpc::CallbackServerContext* call,
                                                            const v1::GetSceneRequest* request,
                                                            v1::GetSceneResponse* response) {
  const Clock::time_point start = Clock::now();
  const Result<ServiceContext*> map = maps_.Authorize(*call, Rpc::kGetScene, request->map_id());
  if (!map.ok()) return Reject(maps_.shared(), call, "GetScene", start, map.status());
  ServiceContext& context = **map;
  if (Status s = ValidateGetScene(*request); !s.ok()) return Reject(context, call, "GetScene", start, s);
  const Result<SceneDetails> scene = context.store.GetScene(SceneId{request->scene_id()});
  if (scene.ok()) ToProto(*scene, request->include_thumbnail(), response);
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  FinishUnary(context, reactor, "GetScene", start, ToGrpcStatus(scene.status()));
  return reactor;
}

grpc::ServerUnaryReactor* PlaceRecognitionService::GetStats(grpc::CallbackServerContext* call,
                                                            const v1::GetStatsRequest* request,
                                                            v1::GetStatsResponse* response) {
  const Clock::time_point start = Clock::now();
  const Result<ServiceContext*> map = maps_.Authorize(*call, Rpc::kGetStats, request->map_id());
  if (!map.ok()) return Reject(maps_.shared(), call, "GetStats", start, map.status());
  ServiceContext& context = **map;
  const Result<ServerStats> stats = ReadServerStats(context);
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  if (stats.ok()) {
    ToProto(*stats, response);
    v1::Limits* limits = response->mutable_limits();
    limits->set_max_message_bytes(context.max_message_bytes);
    limits->set_max_image_side(context.limits.image.max_side);
    limits->set_max_image_pixels(context.limits.image.max_pixels);
    limits->set_max_full_decode_pixels(context.limits.image.max_full_decode_pixels);
    response->set_version(PLACEREC_VERSION);
    response->set_map_id(context.map);
  }
  FinishUnary(context, reactor, "GetStats", start, ToGrpcStatus(stats.status()));
  return reactor;
}

grpc::ServerUnaryReactor* PlaceRecognitionService::ForgetScenes(grpc::CallbackServerContext* call,
                                                                const v1::ForgetScenesRequest* request,
                                                                v1::ForgetScenesResponse* response) {
  const Clock::time_point start = Clock::now();
  const Result<ServiceContext*> map = maps_.Authorize(*call, Rpc::kForgetScenes, request->map_id());
  if (!map.ok()) return Reject(maps_.shared(), call, "ForgetScenes", start, map.status());
  ServiceContext& context = **map;
  if (Status s = ValidateForgetScenes(*request); !s.ok()) return Reject(context, call, "ForgetScenes", start, s);
  const Result<ScenesDeleted> deleted = context.retention.Forget(ToSceneSelection(*request));
  if (deleted.ok()) ToProto(*deleted, response);
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  FinishUnary(context, reactor, "ForgetScenes", start, ToGrpcStatus(deleted.status()));
  return reactor;
}

}  // namespace placerec::server
