// WatchLoops: every loop as it is found, from now or after a given loop id.
#pragma once

#include <grpcpp/grpcpp.h>

#include "placerec/v1/placerec.pb.h"
#include "server/service_context.h"

namespace placerec::server {

// The reactor for one call; it deletes itself when the call is done.
grpc::ServerWriteReactor<v1::LoopEvent>* StartWatchLoops(ServiceContext& context, grpc::CallbackServerContext* call,
                                                         const v1::WatchLoopsRequest& request);

}  // namespace placerec::server
