// The placerec.v1.Extractor service of `placerec-server --role extractor`:
// validate the image as SubmitImage does, describe it on the pool, answer
// the description (convert.h), map the status. Holds nothing between calls.
//
// Thread-safe: gRPC calls the handler from its threads; the pool's workers
// finish the calls.
#pragma once

#include "placerec/v1/placerec.grpc.pb.h"
#include "server/extraction_pool.h"
#include "server/metrics.h"

namespace placerec::server {

class ExtractorService final : public v1::Extractor::CallbackService {
 public:
  // pool and metrics must outlive the service.
  ExtractorService(ExtractionPool& pool, Metrics& metrics, const ImageLimits& limits)
      : pool_(pool), metrics_(metrics), limits_(limits) {}

  grpc::ServerUnaryReactor* Describe(grpc::CallbackServerContext* call, const v1::DescribeRequest* request,
                                     v1::DescribeResponse* response) override;

 private:
  ExtractionPool& pool_;
  Metrics& metrics_;
  const ImageLimits limits_;
};

}  // namespace placerec::server
