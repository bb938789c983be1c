// StreamFrames: one robot's frames in, one answer per frame out, in order.
#pragma once

#include <grpcpp/grpcpp.h>

#include "placerec/v1/placerec.pb.h"
#include "server/service_context.h"

namespace placerec::server {

// The reactor for one call; it deletes itself when the call is done.
grpc::ServerBidiReactor<v1::SubmitImageRequest, v1::FrameResult>* StartStreamFrames(
    ServiceContext& context, grpc::CallbackServerContext* call);

}  // namespace placerec::server
