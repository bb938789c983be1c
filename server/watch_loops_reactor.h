// WatchLoops: every loop as it is found, from now or after a given loop id.
#pragma once

#include <grpcpp/grpcpp.h>

#include "placerec/v1/placerec.pb.h"
#include "server/maps.h"

namespace placerec::server {

// The reactor for one call, watching the map it names; it deletes itself
// when the call is done.
grpc::ServerWriteReactor<v1::LoopEvent>* StartWatchLoops(const ServedMaps& maps, grpc::CallbackServerContext* call,
                                                         const v1::WatchLoopsRequest& request);

}  // namespace placerec::server
