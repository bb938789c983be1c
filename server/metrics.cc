#include "server/metrics.h"

#include <exception>

namespace placerec::server {
namespace {

// From 1 ms to ~16 s: a frame takes ~150 ms on one core, a burst queues it.
prometheus::Histogram::BucketBoundaries SecondsBuckets() {
  return {0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 4, 8, 16};
}

const char* CodeName(grpc::StatusCode code) {
  return StatusCodeName(static_cast<StatusCode>(code));
}

}  // namespace

Metrics::Metrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      requests_(prometheus::BuildCounter()
                    .Name("placerec_requests_total")
                    .Help("RPCs answered, by method and status code")
                    .Register(*registry_)),
      request_seconds_(prometheus::BuildHistogram()
                           .Name("placerec_request_seconds")
                           .Help("RPC latency from receipt to answer, by method")
                           .Register(*registry_)),
      stage_seconds_(prometheus::BuildHistogram()
                         .Name("placerec_stage_seconds")
                         .Help("Time per frame in each pipeline stage, queue, decision and commit")
                         .Register(*registry_)),
      commit_seconds_(prometheus::BuildHistogram()
                          .Name("placerec_commit_seconds")
                          .Help("Time a frame waited for its database commit")
                          .Register(*registry_)
                          .Add({}, SecondsBuckets())),
      queue_depth_(prometheus::BuildGauge()
                       .Name("placerec_frames_in_flight")
                       .Help("Frames and queries admitted and not yet answered")
                       .Register(*registry_)
                       .Add({})),
      index_(prometheus::BuildGauge()
                 .Name("placerec_index")
                 .Help("What the in-memory index of each map holds, by kind")
                 .Register(*registry_)),
      retention_(prometheus::BuildGauge()
                     .Name("placerec_retention")
                     .Help("Retention's limits (0: none) and the scenes evicted and forgotten since the start, by map and kind")
                     .Register(*registry_)),
      sqlite_memory_(prometheus::BuildGauge()
                         .Name("placerec_sqlite_memory_bytes")
                         .Help("SQLite's heap in the process, every map's page caches together")
                         .Register(*registry_)
                         .Add({})) {}

Metrics::~Metrics() = default;

Status Metrics::Serve(const std::string& address) {
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(address);
    exposer_->RegisterCollectable(registry_);
    return Status::Ok();
  } catch (const std::exception& e) {
    return Status(StatusCode::kUnavailable, "metrics: cannot listen on " + address + ": " + e.what());
  }
}

std::string Metrics::bound_ports() const {
  if (!exposer_) return "off";
  std::string out;
  for (const int port : exposer_->GetListeningPorts()) {
    if (!out.empty()) out += ',';
    out += std::to_string(port);
  }
  return out;
}

void Metrics::RecordRequest(std::string_view method, grpc::StatusCode code, double seconds) {
  const std::string name(method);
  requests_.Add({{"method", name}, {"code", CodeName(code)}}).Increment();
  request_seconds_.Add({{"method", name}}, SecondsBuckets()).Observe(seconds);
}

void Metrics::RecordFrame(const FrameTimings& t) {
  const std::pair<const char*, double> stages[] = {
      {"decode", t.stages.decode_ms},         {"sift", t.stages.sift_ms},
      {"superpixels", t.stages.superpixels_ms}, {"graph", t.stages.graph_ms},
      {"sky_ground", t.stages.sky_ground_ms}, {"jigsaw", t.stages.jigsaw_ms},
      {"saliency", t.stages.saliency_ms},     {"queue", t.queue_ms},
      {"decide", t.decide_ms},                {"store", t.store_ms}};
  for (const auto& [stage, ms] : stages) stage_seconds_.Add({{"stage", stage}}, SecondsBuckets()).Observe(ms * 1e-3);
  commit_seconds_.Observe(t.store_ms * 1e-3);
}

void Metrics::RecordQueueDepth(int in_flight) { queue_depth_.Set(in_flight); }

void Metrics::RecordSqliteMemory(std::int64_t bytes) { sqlite_memory_.Set(static_cast<double>(bytes)); }

void Metrics::RecordIndex(const std::string& map, const PlaceDatabaseStats& s) {
  index_.Add({{"map", map}, {"kind", "scenes"}}).Set(static_cast<double>(s.scenes));
  index_.Add({{"map", map}, {"kind", "rehearsals"}}).Set(static_cast<double>(s.rehearsals));
  index_.Add({{"map", map}, {"kind", "objects"}}).Set(static_cast<double>(s.objects));
  index_.Add({{"map", map}, {"kind", "descriptors"}}).Set(static_cast<double>(s.descriptors));
  index_.Add({{"map", map}, {"kind", "landmarks"}}).Set(static_cast<double>(s.landmarks));
  index_.Add({{"map", map}, {"kind", "memory_bytes"}}).Set(static_cast<double>(s.memory_bytes));
}

void Metrics::RecordRetention(const std::string& map, const RetentionOptions& limits,
                              const SceneRetention::Counts& counts) {
  retention_.Add({{"map", map}, {"kind", "max_scenes"}}).Set(static_cast<double>(limits.max_scenes));
  retention_.Add({{"map", map}, {"kind", "max_index_bytes"}}).Set(static_cast<double>(limits.max_index_bytes));
  retention_.Add({{"map", map}, {"kind", "evicted_scenes"}}).Set(static_cast<double>(counts.evicted_scenes));
  retention_.Add({{"map", map}, {"kind", "evictions"}}).Set(static_cast<double>(counts.evictions));
  retention_.Add({{"map", map}, {"kind", "forgotten_scenes"}}).Set(static_cast<double>(counts.forgotten_scenes));
  retention_.Add({{"map", map}, {"kind", "deleted_loops"}}).Set(static_cast<double>(counts.deleted_loops));
}

}  // namespace placerec::server
