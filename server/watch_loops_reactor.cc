#include "server/watch_loops_reactor.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <deque>
#include <mutex>

#include "server/convert.h"
#include "server/service.h"

namespace placerec::server {
namespace {

constexpr int kCatchUpPage = 200;

class WatchLoopsReactor;

// The watcher's queue, shared with the loop feed (which may deliver from any
// worker thread while the reactor is being torn down): it outlives the
// reactor and forgets it in OnDone.
//
// Catching up from a loop id: the subscription starts first, then the stored
// loops after the id are read page by page; live loops that arrive meanwhile
// wait in `live_`. Loop ids follow commit order, so once a page shows id M,
// every loop with an id <= M is in the store: live loops with ids <= the
// highest read are duplicates and are dropped.
class WatchState final : public LoopSubscriber {
 public:
  WatchState(std::optional<RobotId> robot, std::int64_t from_loop_id, int max_pending)
      : robot_(std::move(robot)), catching_up_(from_loop_id > 0), highest_read_(from_loop_id),
        max_pending_(max_pending) {}

  void Attach(WatchLoopsReactor* reactor) {
    std::lock_guard lock(mutex_);
    reactor_ = reactor;
  }
  void Detach() {
    std::lock_guard lock(mutex_);
    reactor_ = nullptr;
  }

  void Deliver(const LoopRecord& loop) override;
  void Closed() override;

  // The reactor's step: the next write, or Finish, decided under the lock
  // and started after it. Catch-up pages are read only when allow_read.
  void Step(bool allow_read);
  void WriteDone(bool ok);
  void Cancelled();
  // The request was bad: the call ends with this status at the first step.
  void Refuse(grpc::Status status) {
    std::lock_guard lock(mutex_);
    EndWith(std::move(status));
  }
  grpc::Status final_status() const { return final_status_; }

 private:
  bool Wanted(const LoopRecord& loop) const {
    return !robot_ || loop.query_robot == *robot_ || loop.loop.robot == *robot_;
  }
  void Enqueue(const LoopRecord& loop);  // mutex_ held
  void EndWith(grpc::Status status);     // mutex_ held
  void ReadPage(ServiceContext& context);

  const std::optional<RobotId> robot_;
  std::mutex mutex_;
  WatchLoopsReactor* reactor_ = nullptr;  // guarded by mutex_; null once the call is done
  bool catching_up_;                      // guarded by mutex_
  bool reading_page_ = false;             // guarded by mutex_
  std::int64_t highest_read_;             // guarded by mutex_
  std::deque<v1::LoopEvent> pending_;     // to write; guarded by mutex_
  std::vector<LoopRecord> live_;          // arrived while catching up; guarded by mutex_
  v1::LoopEvent outgoing_;                // the write buffer; guarded by writing_
  bool writing_ = false;                  // guarded by mutex_
  bool ending_ = false;                   // guarded by mutex_
  bool finished_ = false;                 // guarded by mutex_
  grpc::Status final_status_;             // guarded by mutex_ until finished_
  const int max_pending_;
};

class WatchLoopsReactor final : public grpc::ServerWriteReactor<v1::LoopEvent> {
 public:
  WatchLoopsReactor(ServiceContext& context, std::shared_ptr<WatchState> state)
      : context_(context), state_(std::move(state)), start_(Clock::now()) {
    state_->Attach(this);
  }

  void Begin() {
    if (!context_.feed.Subscribe(state_)) state_->Closed();
    state_->Step(/*allow_read=*/true);
  }

  void OnWriteDone(bool ok) override { state_->WriteDone(ok); }
  void OnCancel() override { state_->Cancelled(); }
  void OnDone() override {
    state_->Detach();
    context_.feed.Unsubscribe(state_.get());
    context_.metrics.RecordRequest("WatchLoops", state_->final_status().error_code(),
                                   std::chrono::duration<double>(Clock::now() - start_).count());
    delete this;
  }

  ServiceContext& context() { return context_; }

 private:
  ServiceContext& context_;
  const std::shared_ptr<WatchState> state_;
  const Clock::time_point start_;
};

void WatchState::Enqueue(const LoopRecord& loop) {
  if (!Wanted(loop) || loop.id <= highest_read_) return;
  if (static_cast<int>(pending_.size()) >= max_pending_) {
    EndWith(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                         "the watcher fell too far behind; reconnect with from_loop_id set to the last id received"));
    return;
  }
  ToProto(loop, &pending_.emplace_back());
}

void WatchState::EndWith(grpc::Status status) {
  if (ending_) return;
  ending_ = true;
  final_status_ = std::move(status);
}

void WatchState::Deliver(const LoopRecord& loop) {
  {
    std::lock_guard lock(mutex_);
    if (reactor_ == nullptr || ending_) return;
    if (catching_up_) {
      if (static_cast<int>(live_.size()) >= max_pending_) {
        EndWith(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "too many loops arrived while catching up"));
      } else {
        live_.push_back(loop);
      }
    } else {
      Enqueue(loop);
    }
  }
  Step(/*allow_read=*/false);
}

void WatchState::Closed() {
  {
    std::lock_guard lock(mutex_);
    EndWith(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down"));
  }
  Step(/*allow_read=*/false);
}

void WatchState::WriteDone(bool ok) {
  {
    std::lock_guard lock(mutex_);
    writing_ = false;
    if (!ok) EndWith(grpc::Status(grpc::StatusCode::CANCELLED, "the watcher went away"));
  }
  Step(/*allow_read=*/true);
}

void WatchState::Cancelled() {
  {
    std::lock_guard lock(mutex_);
    EndWith(grpc::Status(grpc::StatusCode::CANCELLED, "the watcher cancelled"));
  }
  Step(/*allow_read=*/false);
}

void WatchState::ReadPage(ServiceContext& context) {
  LoopFilter filter;
  filter.robot = robot_;
  std::int64_t after = 0;
  {
    std::lock_guard lock(mutex_);
    after = highest_read_;
  }
  filter.after_id = after;
  filter.limit = kCatchUpPage;
  Result<std::vector<LoopRecord>> page = context.store.ListLoops(filter);
  std::lock_guard lock(mutex_);
  reading_page_ = false;
  if (!page.ok()) {
    EndWith(ToGrpcStatus(page.status()));
    return;
  }
  for (const LoopRecord& loop : *page) ToProto(loop, &pending_.emplace_back());
  if (!page->empty()) highest_read_ = page->back().id;
  if (static_cast<int>(page->size()) < kCatchUpPage) {
    catching_up_ = false;
    std::sort(live_.begin(), live_.end(), [](const LoopRecord& a, const LoopRecord& b) { return a.id < b.id; });
    for (const LoopRecord& loop : live_) Enqueue(loop);
    live_.clear();
  }
}

void WatchState::Step(bool allow_read) {
  for (;;) {
    WatchLoopsReactor* reactor = nullptr;
    bool write = false;
    bool finish = false;
    bool read_page = false;
    {
      std::lock_guard lock(mutex_);
      if (reactor_ == nullptr || finished_) return;
      reactor = reactor_;
      if (!writing_ && !ending_ && !pending_.empty()) {
        outgoing_ = std::move(pending_.front());
        pending_.pop_front();
        writing_ = write = true;
      } else if (!writing_ && !ending_ && catching_up_ && !reading_page_ && allow_read) {
        reading_page_ = read_page = true;
      } else if (!writing_ && !reading_page_ && ending_) {
        finished_ = finish = true;
      }
    }
    if (write) reactor->StartWrite(&outgoing_);
    if (finish) reactor->Finish(final_status_);
    if (!read_page) return;
    ReadPage(reactor->context());
  }
}

}  // namespace

grpc::ServerWriteReactor<v1::LoopEvent>* StartWatchLoops(const ServedMaps& maps, grpc::CallbackServerContext* call,
                                                         const v1::WatchLoopsRequest& request) {
  const Result<ServiceContext*> map = maps.Authorize(*call, Rpc::kWatchLoops, request.map_id());
  // A refused call ends at its first step, on the first map's (unread) feed.
  ServiceContext& context = map.ok() ? **map : maps.shared();
  std::optional<RobotId> robot;
  if (!request.robot_id().empty()) robot = RobotId{request.robot_id()};
  auto state = std::make_shared<WatchState>(std::move(robot), request.from_loop_id(), context.watch_buffer);
  // gRPC's callback API owns reactors by raw pointer: it calls OnDone, which deletes.
  auto* reactor = new WatchLoopsReactor(context, state);
  Status s = map.status();
  if (s.ok()) s = ValidateWatchLoops(request);
  if (!s.ok()) {
    LogRejected("WatchLoops", call, s);
    state->Refuse(ToGrpcStatus(s));
  }
  reactor->Begin();
  return reactor;
}

}  // namespace placerec::server
