#include "server/connection_limits.h"

#include <malloc.h>

#include <grpc/grpc.h>
#include <grpcpp/resource_quota.h>

namespace placerec::server {
namespace {

int Milliseconds(double seconds) { return static_cast<int>(seconds * 1000.0); }

// Channel arguments are ints of milliseconds: at most INT_MAX ms, about 24 days.
constexpr double kMaxSeconds = 2'000'000.0;

}  // namespace

Status ConnectionLimits::Validate() const {
  if (max_concurrent_streams < 1) return InvalidArgumentError("--max-concurrent-streams must be >= 1");
  if (!(max_connection_idle_s > 0.0 && max_connection_idle_s <= kMaxSeconds)) {
    return InvalidArgumentError("--max-connection-idle must be in (0, 2e6] seconds");
  }
  if (memory_quota_mb < 0) return InvalidArgumentError("--memory-quota must be >= 0 MB");
  if (!(max_connection_age_s >= 0.0 && max_connection_age_s <= kMaxSeconds)) {
    return InvalidArgumentError("--max-connection-age must be in [0, 2e6] seconds");
  }
  if (!(max_connection_age_grace_s >= 0.0 && max_connection_age_grace_s <= kMaxSeconds)) {
    return InvalidArgumentError("--max-connection-age-grace must be in [0, 2e6] seconds");
  }
  return Status::Ok();
}

void ApplyConnectionLimits(const ConnectionLimits& limits, grpc::ServerBuilder& builder) {
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, limits.max_concurrent_streams);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS, Milliseconds(limits.max_connection_idle_s));
  if (limits.memory_quota_mb > 0) {
    grpc::ResourceQuota quota("placerec");
    quota.Resize(static_cast<std::size_t>(limits.memory_quota_mb) << 20);
    builder.SetResourceQuota(quota);
  }
  if (limits.max_connection_age_s > 0.0) {
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, Milliseconds(limits.max_connection_age_s));
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS, Milliseconds(limits.max_connection_age_grace_s));
  }
}

MemoryTrimmer::MemoryTrimmer(std::chrono::milliseconds interval) {
  if (interval.count() > 0) thread_ = std::thread([this, interval] { Run(interval); });
}

MemoryTrimmer::~MemoryTrimmer() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  stop_requested_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void MemoryTrimmer::Run(std::chrono::milliseconds interval) {
  std::unique_lock lock(mutex_);
  while (!stop_requested_.wait_for(lock, interval, [this] { return stopping_; })) {
    lock.unlock();
    malloc_trim(0);
    lock.lock();
  }
}

}  // namespace placerec::server
