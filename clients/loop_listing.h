// Pages through ListLoops for `placerec loops` and `placerec show-loop`.
//
//   placerec::v1::ListLoopsRequest filter;
//   filter.set_robot_id("r1");
//   grpc::Status s = ForEachLoop(*stub, connection, filter, [&](const LoopEvent& e) {
//     Print(e);
//     return true;   // false stops early
//   });
//
// Each page is its own call with the connection's deadline. Thread-compatible.
#pragma once

#include <functional>

#include "clients/grpc_client.h"
#include "placerec/v1/placerec.grpc.pb.h"

namespace placerec::cli {

// Calls `visit` for every loop matching `filter` (its page fields are
// ignored), oldest first, until it returns false. A failed call's status is
// returned; a server whose page token does not advance is INTERNAL.
grpc::Status ForEachLoop(placerec::v1::PlaceRecognition::Stub& stub, const Connection& connection,
                         const placerec::v1::ListLoopsRequest& filter,
                         const std::function<bool(const placerec::v1::LoopEvent&)>& visit);

}  // namespace placerec::cli
