// The frame path of the service, without gRPC: a bounded pool of workers
// that run the pipeline on frames of many robots in parallel, and a few
// decider threads that then decide, store and apply each robot's frames one
// at a time in the order they were admitted (architecture.md: "committed
// before the robot is answered", "a robot's frames are decided in capture
// order; different robots run in parallel"). The deciders wait for the
// commit (fsync) so that a pipeline worker never does.
//
//   FrameProcessor processor(options, database, store, on_loops);
//   Status admitted = processor.SubmitFrame(std::move(request), [](Result<FrameOutcome> r) { ... });
//   if (!admitted.ok()) ...           // RESOURCE_EXHAUSTED (full) or UNAVAILABLE (stopping): no callback
//   processor.Shutdown(deadline);     // finishes in-flight work, fails the rest, joins the workers
//
// Thread-safe. Every admitted request gets exactly one callback, on a
// worker thread; callbacks must not block for long.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/places/place_database.h"
#include "core/segmentation/pipeline.h"
#include "core/status.h"
#include "core/thumbnail.h"
#include "server/scene_extractor.h"
#include "storage/store.h"

namespace placerec::server {

struct FrameProcessorOptions {
  int worker_threads = 2;        // extractions running at once: pipelines here, or calls to the extractor pool
  int queue_depth = 8;           // admitted frames beyond the running ones
  int decide_threads = 2;        // threads deciding, storing and applying frames (robots' lanes) at once
  // One robot's share (issue 17): a robot with this many frames admitted and
  // unanswered gets RESOURCE_EXHAUSTED for more, so it holds at most 4 of
  // the default 10 places (two streams' --stream-window); 0: no cap.
  int max_robot_in_flight = 4;
  // Frames a second one robot may submit (a token bucket holding one
  // second's frames, at least one); beyond, RESOURCE_EXHAUSTED. 0: no cap
  // (the default: the right rate is the robots' camera rate, a deployment's).
  double max_robot_rate = 0.0;
  PipelineOptions pipeline;      // one Pipeline per worker when extraction runs in this process
  bool thumbnails = true;        // encode a thumbnail per stored scene
  ThumbnailOptions thumbnail;
};

// What the caller is: its deadline and whether it has gone away.
struct CallerState {
  Clock::time_point deadline = Clock::time_point::max();
  std::function<bool()> cancelled;  // true once the caller has gone; may be empty
  bool Gone() const;
  Status GoneStatus() const;        // DEADLINE_EXCEEDED or CANCELLED
};

struct FrameRequest {
  RobotId robot;
  double capture_time = 0.0;       // seconds
  double receive_time = 0.0;       // seconds since the Unix epoch
  std::string image;               // JPEG or PNG bytes, already checked by validation
  Clock::time_point received = Clock::now();
  CallerState caller;
};

struct QueryRequest {
  std::string image;
  int max_results = 10;
  Clock::time_point received = Clock::now();
  CallerState caller;
};

// Counts of one frame (Table 1 of the paper, per frame).
struct FrameCounts {
  int sift_keypoints = 0;
  int regions = 0;
  int salient_objects = 0;
  int stored_descriptors = 0;
  int index_objects = 0;
};

struct FrameTimings {
  StageTimings stages;     // the pipeline's own
  double queue_ms = 0.0;   // admitted until a worker took it
  double decide_ms = 0.0;  // steps 3-5 (or the read-only query)
  double store_ms = 0.0;   // WriteFrame until committed
  double total_ms = 0.0;   // admitted until answered
};

struct FrameOutcome {
  SceneId scene;                  // the frame's new scene, or the one it was rehearsed into
  bool rehearsed = false;         // not stored: `scene` was strengthened instead (RehearsalOptions)
  std::vector<LoopRecord> loops;  // stored, with ids; best score first
  FrameCounts counts;
  FrameTimings timings;
};

struct QueryOutcome {
  std::vector<Loop> candidates;
  FrameCounts counts;
  FrameTimings timings;
};

using FrameCallback = std::function<void(Result<FrameOutcome>)>;
using QueryCallback = std::function<void(Result<QueryOutcome>)>;
using LoopListener = std::function<void(const std::vector<LoopRecord>&)>;

class FrameProcessor {
 public:
  // database and store must outlive the processor; on_loops is called with
  // each stored frame's loops after they are applied (may be empty). Each
  // worker describes its frames with an extractor of make_extractor's (empty:
  // the pipeline in this process, options.pipeline).
  FrameProcessor(const FrameProcessorOptions& options, PlaceDatabase& database, Store& store, LoopListener on_loops,
                 ExtractorFactory make_extractor = {});
  ~FrameProcessor();  // Shutdown(now) if not done
  FrameProcessor(const FrameProcessor&) = delete;
  FrameProcessor& operator=(const FrameProcessor&) = delete;

  // Admits a frame or refuses it at once (RESOURCE_EXHAUSTED when
  // worker_threads + queue_depth requests are in flight, or the robot is at
  // max_robot_in_flight or over max_robot_rate; UNAVAILABLE when shutting
  // down); refused requests get no callback.
  Status SubmitFrame(FrameRequest request, FrameCallback done);
  Status SubmitQuery(QueryRequest request, QueryCallback done);

  // Stops admitting, lets in-flight work finish until `deadline`, then fails
  // what is left with UNAVAILABLE, and joins the workers. Idempotent.
  void Shutdown(Clock::time_point deadline);

  int in_flight() const;           // admitted and not yet answered (left just before the callback)
  int capacity() const { return capacity_; }
  int worker_threads() const { return options_.worker_threads; }

 private:
  struct RobotLane;
  using Task = std::function<void(SceneExtractor&)>;

  // Admits the task make_task builds (under mutex_), or refuses: at
  // capacity, or when make_task returns a Status.
  Status Admit(const std::function<Result<Task>()>& make_task);
  // The robot's caps, under mutex_: counts the frame in when within them.
  Status AdmitRobotFrame(RobotLane& lane, const RobotId& robot);
  void WorkerLoop();
  void DeciderLoop();
  void ScheduleDrain(std::shared_ptr<RobotLane> lane);
  void RunFrame(SceneExtractor& extractor, std::uint64_t ticket, const std::shared_ptr<RobotLane>& lane,
                FrameRequest request, FrameCallback done);
  void RunQuery(SceneExtractor& extractor, QueryRequest request, QueryCallback done);
  Result<QueryOutcome> AnswerQuery(SceneExtractor& extractor, const QueryRequest& request) const;
  void DrainLane(RobotLane& lane);
  Result<FrameOutcome> DecideStoreApply(FrameRequest& request, Extraction& described);
  // A request answered; lane is its robot's (null for a query).
  void Finished(RobotLane* lane);

  const FrameProcessorOptions options_;
  const int capacity_;
  PlaceDatabase& database_;
  Store& store_;
  const LoopListener on_loops_;
  const ExtractorFactory make_extractor_;

  mutable std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable idle_;
  std::deque<Task> queue_;                                            // guarded by mutex_
  int in_flight_ = 0;                                                 // guarded by mutex_
  bool accepting_ = true;                                             // guarded by mutex_
  bool stopping_ = false;                                             // guarded by mutex_
  std::unordered_map<std::string, std::shared_ptr<RobotLane>> lanes_;  // guarded by mutex_
  std::atomic<bool> abandon_{false};  // past the shutdown deadline: fail instead of working
  std::deque<std::shared_ptr<RobotLane>> lanes_to_drain_;  // guarded by mutex_
  bool deciders_stopping_ = false;                         // guarded by mutex_
  std::condition_variable drain_ready_;
  std::vector<std::thread> workers_;
  std::vector<std::thread> deciders_;
};

}  // namespace placerec::server
