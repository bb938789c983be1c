// The extractor role's work (`placerec-server --role extractor`): a bounded
// pool of pipeline workers describing frames for index servers, nothing kept.
// Beyond workers + queue depth a frame is refused at once, so memory stays
// bounded by that many images, as on the index server.
//
//   ExtractionPool pool(options);
//   Status admitted = pool.Submit(std::move(job), [](Result<Extraction> e) { ... });
//   pool.Shutdown(deadline);   // finishes in-flight work, fails the rest, joins
//
// Thread-safe. Every admitted job gets exactly one callback, on a worker thread.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/frame_processor.h"
#include "server/scene_extractor.h"

namespace placerec::server {

struct ExtractionPoolOptions {
  int worker_threads = 2;    // pipelines running at once: one per core
  int queue_depth = 8;       // jobs admitted beyond the running ones
  PipelineOptions pipeline;  // each worker's Pipeline
};

struct ExtractionJob {
  std::string image;                          // JPEG or PNG bytes, already checked by validation
  std::optional<ThumbnailOptions> thumbnail;  // the thumbnail asked for, if any
  CallerState caller;                         // dropped unworked once gone
};

using ExtractionCallback = std::function<void(Result<Extraction>)>;

class ExtractionPool {
 public:
  explicit ExtractionPool(const ExtractionPoolOptions& options);
  ~ExtractionPool();  // Shutdown(now) if not done
  ExtractionPool(const ExtractionPool&) = delete;
  ExtractionPool& operator=(const ExtractionPool&) = delete;

  // Admits the job, or refuses it at once without a callback:
  // RESOURCE_EXHAUSTED at capacity, UNAVAILABLE when shutting down.
  Status Submit(ExtractionJob job, ExtractionCallback done);

  // Stops admitting, lets admitted jobs finish until `deadline`, fails the
  // rest with UNAVAILABLE, joins the workers. Idempotent.
  void Shutdown(Clock::time_point deadline);

  int in_flight() const;

 private:
  struct Queued {
    ExtractionJob job;
    ExtractionCallback done;
  };
  void WorkerLoop();
  Result<Extraction> Run(SceneExtractor& extractor, const ExtractionJob& job) const;

  const ExtractionPoolOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable idle_;
  std::deque<Queued> queue_;  // guarded by mutex_
  int in_flight_ = 0;         // admitted and not yet answered; guarded by mutex_
  bool accepting_ = true;     // guarded by mutex_
  bool stopping_ = false;     // guarded by mutex_
  bool abandon_ = false;      // past the shutdown deadline: fail instead of working; guarded by mutex_
  std::vector<std::thread> workers_;
};

}  // namespace placerec::server
