#include "server/frame_processor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>

#include "server/drain.h"
#include "server/token_bucket.h"

namespace placerec::server {
namespace {

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

FrameCounts CountsOf(const SceneDescription& scene) {
  FrameCounts counts;
  counts.sift_keypoints = scene.sift_total;
  counts.regions = static_cast<int>(scene.regions.size());
  counts.salient_objects = static_cast<int>(scene.salient_objects.size());
  counts.stored_descriptors = scene.sift_kept;
  return counts;
}

Status Unavailable() { return Status(StatusCode::kUnavailable, "the server is shutting down"); }

}  // namespace

bool CallerState::Gone() const { return Clock::now() > deadline || (cancelled && cancelled()); }

Status CallerState::GoneStatus() const {
  if (Clock::now() > deadline) return Status(StatusCode::kDeadlineExceeded, "the caller's deadline passed; frame dropped");
  return Status(StatusCode::kCancelled, "the caller went away; frame dropped");
}

// A robot's frames, decided in admission order: tickets are handed out at
// admission; a frame whose pipeline finished waits in `ready` until every
// earlier ticket of the robot is done.
struct FrameProcessor::RobotLane {
  struct Ready {
    FrameRequest request;
    Result<Extraction> described;
    FrameCallback done;
    double queue_ms = 0.0;
  };
  std::uint64_t next_ticket = 0;  // guarded by FrameProcessor::mutex_
  std::mutex mutex;
  std::map<std::uint64_t, Ready> ready;  // guarded by mutex
  std::uint64_t next_to_decide = 0;      // guarded by mutex
  bool draining = false;                 // a worker is deciding this robot's frames; guarded by mutex
  int in_flight = 0;                     // admitted and unanswered; guarded by FrameProcessor::mutex_
  std::optional<TokenBucket> rate;       // with max_robot_rate; guarded by FrameProcessor::mutex_
};

FrameProcessor::FrameProcessor(const FrameProcessorOptions& options, PlaceDatabase& database, Store& store,
                               LoopListener on_loops, ExtractorFactory make_extractor)
    : options_(options),
      capacity_(options.worker_threads + options.queue_depth),
      database_(database),
      store_(store),
      on_loops_(std::move(on_loops)),
      make_extractor_(make_extractor ? std::move(make_extractor) : PipelineExtractors(options.pipeline)) {
  workers_.reserve(static_cast<std::size_t>(options.worker_threads));
  for (int i = 0; i < options.worker_threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
  deciders_.reserve(static_cast<std::size_t>(options.decide_threads));
  for (int i = 0; i < options.decide_threads; ++i) deciders_.emplace_back([this] { DeciderLoop(); });
}

FrameProcessor::~FrameProcessor() { Shutdown(Clock::now()); }

Status FrameProcessor::Admit(const std::function<Result<Task>()>& make_task) {
  {
    std::lock_guard lock(mutex_);
    if (!accepting_) return Unavailable();
    if (in_flight_ >= capacity_) {
      return ResourceExhaustedError("the server is at capacity (" + std::to_string(capacity_) +
                                    " frames in flight); retry later");
    }
    Result<Task> task = make_task();
    if (!task.ok()) return task.status();
    ++in_flight_;
    queue_.push_back(std::move(*task));
  }
  work_ready_.notify_one();
  return Status::Ok();
}

Status FrameProcessor::AdmitRobotFrame(RobotLane& lane, const RobotId& robot) {
  const int most = options_.max_robot_in_flight;
  if (most > 0 && lane.in_flight >= most) {
    return ResourceExhaustedError("robot " + robot.value + " has " + std::to_string(most) +
                                  " frames in flight, its limit; retry after an answer");
  }
  if (options_.max_robot_rate > 0.0) {
    const Clock::time_point now = Clock::now();
    if (!lane.rate) lane.rate.emplace(options_.max_robot_rate, std::max(1.0, options_.max_robot_rate), now);
    if (!lane.rate->Take(now)) {
      return ResourceExhaustedError("robot " + robot.value + " is over its rate of " +
                                    std::to_string(options_.max_robot_rate) + " frames/s; retry later");
    }
  }
  ++lane.in_flight;
  return Status::Ok();
}

Status FrameProcessor::SubmitFrame(FrameRequest request, FrameCallback done) {
  // Runs under mutex_, so tickets follow admission order.
  return Admit([&]() -> Result<Task> {
    std::shared_ptr<RobotLane>& slot = lanes_[request.robot.value];
    if (!slot) slot = std::make_shared<RobotLane>();
    if (Status capped = AdmitRobotFrame(*slot, request.robot); !capped.ok()) return capped;
    const std::uint64_t ticket = slot->next_ticket++;
    return Task([this, ticket, lane = slot, request = std::move(request),
                 done = std::move(done)](SceneExtractor& extractor) mutable {
      RunFrame(extractor, ticket, lane, std::move(request), std::move(done));
    });
  });
}

Status FrameProcessor::SubmitQuery(QueryRequest request, QueryCallback done) {
  return Admit([&]() -> Result<Task> {
    return Task([this, request = std::move(request), done = std::move(done)](SceneExtractor& extractor) mutable {
      RunQuery(extractor, std::move(request), std::move(done));
    });
  });
}

void FrameProcessor::WorkerLoop() {
  const std::unique_ptr<SceneExtractor> extractor = make_extractor_();
  for (;;) {
    Task task;
    {
      std::unique_lock lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and nothing left: every admitted task has run
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    task(*extractor);
  }
}

// A lane may be scheduled more than once: DrainLane returns at once when
// another decider is already draining it, and that one sees the new frame.
void FrameProcessor::ScheduleDrain(std::shared_ptr<RobotLane> lane) {
  {
    std::lock_guard lock(mutex_);
    lanes_to_drain_.push_back(std::move(lane));
  }
  drain_ready_.notify_one();
}

void FrameProcessor::DeciderLoop() {
  for (;;) {
    std::shared_ptr<RobotLane> lane;
    {
      std::unique_lock lock(mutex_);
      drain_ready_.wait(lock, [&] { return deciders_stopping_ || !lanes_to_drain_.empty(); });
      if (lanes_to_drain_.empty()) return;  // stopping, and the workers have scheduled their last
      lane = std::move(lanes_to_drain_.front());
      lanes_to_drain_.pop_front();
    }
    DrainLane(*lane);
  }
}

void FrameProcessor::Finished(RobotLane* lane) {
  std::lock_guard lock(mutex_);
  if (lane != nullptr) --lane->in_flight;
  --in_flight_;
  if (in_flight_ == 0) idle_.notify_all();
}

void FrameProcessor::RunFrame(SceneExtractor& extractor, std::uint64_t ticket, const std::shared_ptr<RobotLane>& lane,
                              FrameRequest request, FrameCallback done) {
  const double queue_ms = MsSince(request.received);
  Result<Extraction> described = Unavailable();  // past the shutdown deadline
  if (!abandon_) {
    described = request.caller.Gone()
                    ? Result<Extraction>(request.caller.GoneStatus())
                    : extractor.Extract(request.image, options_.thumbnails ? &options_.thumbnail : nullptr,
                                        request.caller.deadline);
  }
  request.image.clear();
  request.image.shrink_to_fit();
  {
    std::lock_guard lock(lane->mutex);
    lane->ready.emplace(ticket,
                        RobotLane::Ready{std::move(request), std::move(described), std::move(done), queue_ms});
  }
  ScheduleDrain(lane);
}

void FrameProcessor::DrainLane(RobotLane& lane) {
  std::unique_lock lock(lane.mutex);
  if (lane.draining) return;
  lane.draining = true;
  for (;;) {
    const auto it = lane.ready.find(lane.next_to_decide);
    if (it == lane.ready.end()) break;
    RobotLane::Ready ready = std::move(it->second);
    lane.ready.erase(it);
    ++lane.next_to_decide;
    lock.unlock();
    Result<FrameOutcome> outcome = ready.described.ok() ? DecideStoreApply(ready.request, *ready.described)
                                                        : Result<FrameOutcome>(ready.described.status());
    if (outcome.ok()) outcome->timings.queue_ms = ready.queue_ms;
    // The place is given back before the answer goes out, so a client that
    // has its answer finds the place free (the robot's cap too).
    Finished(&lane);
    ready.done(std::move(outcome));
    lock.lock();
  }
  lane.draining = false;
}

Result<FrameOutcome> FrameProcessor::DecideStoreApply(FrameRequest& request, Extraction& described) {
  if (abandon_) return Unavailable();
  if (request.caller.Gone()) return request.caller.GoneStatus();
  // A robot's capture times increase strictly: the same time again is the
  // same frame sent again after its answer was lost (a restart, a network
  // cut), so it is not stored twice; an earlier time is out of order.
  if (const std::optional<SceneId> stored = database_.FindScene(request.robot, request.capture_time)) {
    return Status(StatusCode::kAlreadyExists, "this robot's frame of that capture time is already stored (or "
                                              "rehearsed) as scene " + std::to_string(stored->value));
  }
  if (const std::optional<double> last = database_.LastCaptureTime(request.robot);
      last && request.capture_time < *last) {
    return InvalidArgumentError("capture time " + std::to_string(request.capture_time) +
                                " s is earlier than this robot's previous frame (" + std::to_string(*last) + " s)");
  }
  FrameOutcome outcome;
  outcome.counts = CountsOf(described.scene);
  outcome.timings.stages = described.scene.timings;
  const Clock::time_point decide_start = Clock::now();
  Result<Decision> decision = database_.Decide(described.scene, request.robot, request.capture_time);
  if (!decision.ok()) return decision.status();
  outcome.timings.decide_ms = MsSince(decide_start);
  outcome.scene = decision->place();
  outcome.rehearsed = decision->rehearsal.has_value();
  outcome.counts.index_objects = decision->stats.index_objects;

  const Clock::time_point store_start = Clock::now();
  Result<FrameWritten> written =
      store_.WriteFrame(FrameRecord{*decision, request.receive_time, std::move(described.thumbnail)});
  outcome.timings.store_ms = MsSince(store_start);
  if (!written.ok()) {
    spdlog::error("frame of robot {} not stored: {}", request.robot.value, written.status().ToString());
    return written.status();
  }
  database_.Apply(*decision);
  outcome.loops = std::move(written->loops);
  if (on_loops_) on_loops_(outcome.loops);
  outcome.timings.total_ms = MsSince(request.received);
  return outcome;
}

Result<QueryOutcome> FrameProcessor::AnswerQuery(SceneExtractor& extractor, const QueryRequest& request) const {
  if (request.caller.Gone()) return request.caller.GoneStatus();
  const Clock::time_point start = Clock::now();
  Result<Extraction> described = extractor.Extract(request.image, nullptr, request.caller.deadline);
  if (!described.ok()) return described.status();
  QueryOutcome q;
  q.counts = CountsOf(described->scene);
  q.timings.stages = described->scene.timings;
  q.timings.queue_ms = std::chrono::duration<double, std::milli>(start - request.received).count();
  const Clock::time_point decide_start = Clock::now();
  Result<std::vector<Loop>> candidates = database_.Query(described->scene, request.max_results);
  if (!candidates.ok()) return candidates.status();
  q.timings.decide_ms = MsSince(decide_start);
  q.timings.total_ms = MsSince(request.received);
  q.candidates = std::move(*candidates);
  return q;
}

void FrameProcessor::RunQuery(SceneExtractor& extractor, QueryRequest request, QueryCallback done) {
  Result<QueryOutcome> outcome = abandon_ ? Result<QueryOutcome>(Unavailable()) : AnswerQuery(extractor, request);
  Finished(nullptr);
  done(std::move(outcome));
}

void FrameProcessor::Shutdown(Clock::time_point deadline) {
  {
    std::unique_lock lock(mutex_);
    accepting_ = false;
    if (!WaitForIdle(lock, idle_, deadline, in_flight_)) abandon_ = true;
    stopping_ = true;
  }
  work_ready_.notify_all();
  JoinAll(workers_);
  // Every lane a worker scheduled is drained before the deciders stop.
  {
    std::lock_guard lock(mutex_);
    deciders_stopping_ = true;
  }
  drain_ready_.notify_all();
  JoinAll(deciders_);
}

int FrameProcessor::in_flight() const {
  std::lock_guard lock(mutex_);
  return in_flight_;
}

}  // namespace placerec::server
