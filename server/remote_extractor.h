// The pool of extractor processes behind --extractors (server/README.md
// "Two tiers"): one gRPC channel to every address the target resolves to,
// gRPC's own round_robin load balancing over those its health checks find
// SERVING, and its own retries: a call that fails with UNAVAILABLE (the
// extractor died or is stopping) is sent again, to the next extractor, by
// the channel's service config. Every answer is checked as untrusted input
// (convert.h FromProto) before the frame path sees it.
//
//   Result<ExtractorFactory> pool = RemoteExtractors(options, limits, max_message_bytes);
//   FrameProcessor processor(..., *pool);   // each worker: one call in flight at a time
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <grpcpp/channel.h>

#include "core/status.h"
#include "placerec/v1/placerec.grpc.pb.h"
#include "server/convert.h"
#include "server/scene_extractor.h"

namespace placerec::server {

struct ExtractorPoolOptions {
  // gRPC target of the pool: dns:///extractors:50052 (every address of a
  // Kubernetes headless service), ipv4:127.0.0.1:7001,127.0.0.1:7002; empty:
  // extraction in this process (the embedded default).
  std::string target;
  // Deadline of one frame's extraction, its retries included (the caller's
  // own deadline when that is earlier): 20x a frame's 154 ms pipeline on
  // one core, so a queue of a few frames at an extractor fits.
  double call_timeout_s = 10.0;
  // Attempts of a call answered UNAVAILABLE, each to the next extractor
  // (gRPC caps it at 5): 4 rides out one extractor dying while another restarts.
  int max_attempts = 4;
  bool insecure = false;    // plaintext to the extractors allowed (the server's --insecure) when no ca_file
  std::string ca_file;      // TLS: the CA the extractors' certificates are signed by (TLS whenever given)
  std::string cert_file;    // mutual TLS: this server's client certificate chain
  std::string key_file;     // and its key

  Status Validate() const;
};

// The channel's service config: round_robin, health checks of
// placerec.v1.Extractor, and the retry policy (exposed for the tests).
std::string ExtractorServiceConfig(const ExtractorPoolOptions& options);

// Extractors sharing one channel to the pool. `limits` bounds every answer
// (its thumbnail field is set per call); max_message_bytes bounds the
// messages both ways and the retry buffer (a frame resent must be held).
// InvalidArgument when a PEM file cannot be read.
Result<ExtractorFactory> RemoteExtractors(const ExtractorPoolOptions& options, const DescriptionLimits& limits,
                                          std::int64_t max_message_bytes);

}  // namespace placerec::server
