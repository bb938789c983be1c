// Fan-out of stored loops to live watchers (WatchLoops): the frame path
// publishes each frame's loops after they are committed and applied; every
// subscriber gets each one.
//
//   auto watcher = std::make_shared<MyWatcher>();     // implements LoopSubscriber
//   feed.Subscribe(watcher);
//   feed.Publish(outcome.loops);                       // from the frame path
//   feed.Unsubscribe(watcher.get());
//   feed.Close();                                      // shutdown: every subscriber's Closed()
//
// Thread-safe. Deliver and Closed are called without the feed's lock held,
// possibly from several threads at once and, across frames, not strictly in
// id order (two robots' commits can be published in either order):
// subscribers order or deduplicate by id themselves.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "storage/store.h"

namespace placerec::server {

class LoopSubscriber {
 public:
  virtual ~LoopSubscriber() = default;
  virtual void Deliver(const LoopRecord& loop) = 0;  // must not block
  virtual void Closed() = 0;                          // the feed is shutting down
};

class LoopFeed {
 public:
  // Returns false (and does not subscribe) once the feed is closed.
  bool Subscribe(std::shared_ptr<LoopSubscriber> subscriber);
  void Unsubscribe(const LoopSubscriber* subscriber);
  void Publish(const std::vector<LoopRecord>& loops);
  void Close();
  std::size_t subscribers() const;

 private:
  std::vector<std::shared_ptr<LoopSubscriber>> Snapshot() const;

  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<LoopSubscriber>> subscribers_;  // guarded by mutex_
  bool closed_ = false;                                       // guarded by mutex_
};

}  // namespace placerec::server
