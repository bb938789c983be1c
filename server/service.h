// The placerec.v1.PlaceRecognition service on gRPC's callback API. Each
// handler has the same short shape (style.md): validate, convert, call the
// frame processor or the store with the caller's deadline, map the status.
//
// Thread-safe: gRPC calls the handlers from its own threads; the frame
// path completes them from the processor's workers.
#pragma once

#include "placerec/v1/placerec.grpc.pb.h"
#include "server/maps.h"
#include "server/service_context.h"

namespace placerec::server {

class PlaceRecognitionService final : public v1::PlaceRecognition::CallbackService {
 public:
  // Each call goes to the map it names (server/maps.h); maps outlives the service.
  explicit PlaceRecognitionService(const ServedMaps& maps) : maps_(maps) {}

  grpc::ServerUnaryReactor* SubmitImage(grpc::CallbackServerContext* call, const v1::SubmitImageRequest* request,
                                        v1::SubmitImageResponse* response) override;
  grpc::ServerBidiReactor<v1::SubmitImageRequest, v1::FrameResult>* StreamFrames(
      grpc::CallbackServerContext* call) override;
  grpc::ServerUnaryReactor* QueryPlace(grpc::CallbackServerContext* call, const v1::QueryPlaceRequest* request,
                                       v1::QueryPlaceResponse* response) override;
  grpc::ServerUnaryReactor* ListLoops(grpc::CallbackServerContext* call, const v1::ListLoopsRequest* request,
                                      v1::ListLoopsResponse* response) override;
  grpc::ServerWriteReactor<v1::LoopEvent>* WatchLoops(grpc::CallbackServerContext* call,
                                                      const v1::WatchLoopsRequest* request) override;
  grpc::ServerUnaryReactor* GetScene(grpc::CallbackServerContext* call, const v1::GetSceneRequest* request,
                                     v1::GetSceneResponse* response) override;
  grpc::ServerUnaryReactor* GetStats(grpc::CallbackServerContext* call, const v1::GetStatsRequest* request,
                                     v1::GetStatsResponse* response) override;
  grpc::ServerUnaryReactor* ForgetScenes(grpc::CallbackServerContext* call, const v1::ForgetScenesRequest* request,
                                         v1::ForgetScenesResponse* response) override;

 private:
  const ServedMaps& maps_;
};

// The frame path's request for one validated SubmitImageRequest.
FrameRequest ToFrameRequest(const v1::SubmitImageRequest& request, grpc::CallbackServerContext* call,
                            std::function<bool()> cancelled);

// Logs the frame (debug) and its loops (info), records its metrics.
void RecordFrameOutcome(ServiceContext& context, const RobotId& robot, const Result<FrameOutcome>& outcome);

// Logs a refused request with its reason (never the payload).
void LogRejected(std::string_view method, grpc::CallbackServerContext* call, const Status& status);

}  // namespace placerec::server
