// StreamFrames: one robot's frames in, one answer per frame out, in order.
#pragma once

#include <grpcpp/grpcpp.h>

#include "placerec/v1/placerec.pb.h"
#include "server/maps.h"

namespace placerec::server {

// The reactor for one call, each frame to the map it names (a frame naming
// a map not served is answered NOT_FOUND); it deletes itself when the call is done.
grpc::ServerBidiReactor<v1::SubmitImageRequest, v1::FrameResult>* StartStreamFrames(
    const ServedMaps& maps, grpc::CallbackServerContext* call);

}  // namespace placerec::server
