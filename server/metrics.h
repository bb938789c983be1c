// Prometheus metrics of the service, served on an HTTP port of their own:
// requests by method and status, latency per method and per pipeline stage,
// queue depth, index size, SQLite's memory and commit latency.
//
//   Metrics metrics;
//   Status s = metrics.Serve("127.0.0.1:9464");   // optional: without it nothing is exposed
//   metrics.RecordRequest("SubmitImage", grpc::StatusCode::OK, seconds);
//
// Thread-safe (prometheus-cpp families and metrics lock internally).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <grpcpp/support/status_code_enum.h>
#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include "core/places/place_database.h"
#include "core/status.h"
#include "server/frame_processor.h"
#include "storage/retention.h"

namespace placerec::server {

class Metrics {
 public:
  Metrics();
  ~Metrics();
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // Starts the HTTP endpoint (/metrics). Unavailable when the address cannot be bound.
  Status Serve(const std::string& address);
  // The bound port(s) after Serve (port 0 picks one), "off" before.
  std::string bound_ports() const;

  void RecordRequest(std::string_view method, grpc::StatusCode code, double seconds);
  void RecordFrame(const FrameTimings& timings);
  void RecordQueueDepth(int in_flight);
  void RecordIndex(const std::string& map, const PlaceDatabaseStats& stats);
  void RecordRetention(const std::string& map, const RetentionOptions& limits, const SceneRetention::Counts& counts);
  void RecordSqliteMemory(std::int64_t bytes);

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& request_seconds_;
  prometheus::Family<prometheus::Histogram>& stage_seconds_;
  prometheus::Histogram& commit_seconds_;
  prometheus::Gauge& queue_depth_;
  prometheus::Family<prometheus::Gauge>& index_;
  prometheus::Family<prometheus::Gauge>& retention_;
  prometheus::Gauge& sqlite_memory_;
};

}  // namespace placerec::server
