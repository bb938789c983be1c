#include "server/extractor_service.h"

#include <spdlog/spdlog.h>

#include "server/convert.h"
#include "server/service.h"
#include "server/validation.h"

namespace placerec::server {
namespace {

constexpr char kMethod[] = "Describe";

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

grpc::ServerUnaryReactor* ExtractorService::Describe(grpc::CallbackServerContext* call,
                                                     const v1::DescribeRequest* request,
                                                     v1::DescribeResponse* response) {
  const Clock::time_point start = Clock::now();
  grpc::ServerUnaryReactor* reactor = call->DefaultReactor();
  const auto finish = [this, reactor, start](const Status& status) {
    metrics_.RecordRequest(kMethod, static_cast<grpc::StatusCode>(status.code()), SecondsSince(start));
    reactor->Finish(ToGrpcStatus(status));
  };
  if (Status s = ValidateDescribe(*request, limits_); !s.ok()) {
    LogRejected(kMethod, call, s);
    finish(s);
    return reactor;
  }
  ExtractionJob job;
  job.image = request->image();
  if (request->thumbnail_side() != 0) {
    job.thumbnail.emplace();
    job.thumbnail->max_side = request->thumbnail_side();
  }
  job.caller.deadline = SteadyDeadline(call->deadline());
  job.caller.cancelled = [call] { return call->IsCancelled(); };
  const Status admitted = pool_.Submit(std::move(job), [response, finish](Result<Extraction> extraction) {
    if (extraction.ok()) {
      ToProto(*extraction, response);
      spdlog::debug("described a frame: {} keypoints, {} salient objects, {:.0f} ms",
                    extraction->scene.sift_total, extraction->scene.salient_objects.size(),
                    extraction->scene.timings.total_ms);
    }
    finish(extraction.status());
  });
  if (!admitted.ok()) {
    LogRejected(kMethod, call, admitted);
    finish(admitted);
  }
  return reactor;
}

}  // namespace placerec::server
