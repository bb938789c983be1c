#include "server/extraction_pool.h"

#include "server/drain.h"

namespace placerec::server {

ExtractionPool::ExtractionPool(const ExtractionPoolOptions& options) : options_(options) {
  workers_.reserve(static_cast<std::size_t>(options.worker_threads));
  for (int i = 0; i < options.worker_threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ExtractionPool::~ExtractionPool() { Shutdown(Clock::now()); }

Status ExtractionPool::Submit(ExtractionJob job, ExtractionCallback done) {
  {
    std::lock_guard lock(mutex_);
    if (!accepting_) return Status(StatusCode::kUnavailable, "the extractor is shutting down");
    const int capacity = options_.worker_threads + options_.queue_depth;
    if (in_flight_ >= capacity) {
      return ResourceExhaustedError("the extractor is at capacity (" + std::to_string(capacity) +
                                    " frames in flight); retry later");
    }
    ++in_flight_;
    queue_.push_back(Queued{std::move(job), std::move(done)});
  }
  work_ready_.notify_one();
  return Status::Ok();
}

Result<Extraction> ExtractionPool::Run(SceneExtractor& extractor, const ExtractionJob& job) const {
  {
    std::lock_guard lock(mutex_);
    if (abandon_) return Status(StatusCode::kUnavailable, "the extractor is shutting down");
  }
  if (job.caller.Gone()) return job.caller.GoneStatus();
  return extractor.Extract(job.image, job.thumbnail ? &*job.thumbnail : nullptr, job.caller.deadline);
}

void ExtractionPool::WorkerLoop() {
  PipelineExtractor extractor(options_.pipeline);
  for (;;) {
    Queued queued;
    {
      std::unique_lock lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and nothing left
      queued = std::move(queue_.front());
      queue_.pop_front();
    }
    Result<Extraction> extraction = Run(extractor, queued.job);
    {
      std::lock_guard lock(mutex_);
      if (--in_flight_ == 0) idle_.notify_all();
    }
    queued.done(std::move(extraction));
  }
}

void ExtractionPool::Shutdown(Clock::time_point deadline) {
  {
    std::unique_lock lock(mutex_);
    accepting_ = false;
    if (!WaitForIdle(lock, idle_, deadline, in_flight_)) abandon_ = true;
    stopping_ = true;
  }
  work_ready_.notify_all();
  JoinAll(workers_);
}

int ExtractionPool::in_flight() const {
  std::lock_guard lock(mutex_);
  return in_flight_;
}

}  // namespace placerec::server
