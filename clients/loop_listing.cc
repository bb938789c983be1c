#include "clients/loop_listing.h"

namespace placerec::cli {
namespace {

// The largest page the API allows: fewest round trips.
constexpr int kPageSize = 1000;

}  // namespace

grpc::Status ForEachLoop(placerec::v1::PlaceRecognition::Stub& stub, const Connection& connection,
                         const placerec::v1::ListLoopsRequest& filter,
                         const std::function<bool(const placerec::v1::LoopEvent&)>& visit) {
  placerec::v1::ListLoopsRequest request = filter;
  request.set_page_size(kPageSize);
  request.clear_page_token();
  while (true) {
    grpc::ClientContext context;
    connection.PrepareCall(context);
    placerec::v1::ListLoopsResponse page;
    const grpc::Status status = stub.ListLoops(&context, request, &page);
    if (!status.ok()) return status;
    for (const placerec::v1::LoopEvent& event : page.loops()) {
      if (!visit(event)) return grpc::Status::OK;
    }
    if (page.next_page_token().empty()) return grpc::Status::OK;
    // A token that repeats, or a non-final empty page, would loop forever.
    if (page.next_page_token() == request.page_token() || page.loops_size() == 0) {
      return grpc::Status(grpc::StatusCode::INTERNAL, "the server's ListLoops page token does not advance");
    }
    request.set_page_token(page.next_page_token());
  }
}

}  // namespace placerec::cli
