// What one client connection may hold (issue 17), as the ServerBuilder
// channel arguments of Debian's gRPC 1.51, and the allocator's memory given
// back to the system after bursts.
//
//   ApplyConnectionLimits(options.connection, builder);   // before BuildAndStart
//   MemoryTrimmer trimmer(std::chrono::seconds(5));        // malloc_trim(0) every 5 s
//
// Measured against hostile clients in server/README.md "Hostile clients".
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <grpcpp/server_builder.h>

#include "core/status.h"

namespace placerec::server {

struct ConnectionLimits {
  // HTTP/2 SETTINGS_MAX_CONCURRENT_STREAMS: calls open at once on one
  // connection (gRPC's own default is unlimited). A robot needs 1-2, the
  // web view and operators a few.
  int max_concurrent_streams = 100;
  // A connection with no call for this long is closed with GOAWAY (1,000
  // idle connections cost file descriptors and buffers until then).
  double max_connection_idle_s = 600.0;
  // 0: connections live as long as their client; else each is sent GOAWAY
  // after this long and its calls get max_connection_age_grace_s to finish.
  // Bounds what one connection can do before it must reconnect, and ends
  // long streams too (WatchLoops clients then reconnect), hence off by default.
  double max_connection_age_s = 0.0;
  double max_connection_age_grace_s = 30.0;  // see max_connection_age_s
  // A grpc::ResourceQuota over the memory gRPC's transports allocate
  // (buffers, calls), in MB; 0: none.
  int memory_quota_mb = 0;

  // InvalidArgument when a field is out of range.
  Status Validate() const;
};

void ApplyConnectionLimits(const ConnectionLimits& limits, grpc::ServerBuilder& builder);

// Calls glibc's malloc_trim(0) every `interval` until destroyed: gRPC frees
// what a burst of calls allocated, but glibc keeps the freed pages (a rapid
// reset of 50,000 streams left the server at 277 MB resident; one
// malloc_trim brought it to 73 MB). Thread-safe; a zero interval does nothing.
class MemoryTrimmer {
 public:
  explicit MemoryTrimmer(std::chrono::milliseconds interval);
  ~MemoryTrimmer();
  MemoryTrimmer(const MemoryTrimmer&) = delete;
  MemoryTrimmer& operator=(const MemoryTrimmer&) = delete;

 private:
  void Run(std::chrono::milliseconds interval);

  std::mutex mutex_;
  std::condition_variable stop_requested_;
  bool stopping_ = false;  // guarded by mutex_
  std::thread thread_;
};

}  // namespace placerec::server
