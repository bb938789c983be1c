#include "server/loop_feed.h"

#include <algorithm>

namespace placerec::server {

bool LoopFeed::Subscribe(std::shared_ptr<LoopSubscriber> subscriber) {
  std::lock_guard lock(mutex_);
  if (closed_) return false;
  subscribers_.push_back(std::move(subscriber));
  return true;
}

void LoopFeed::Unsubscribe(const LoopSubscriber* subscriber) {
  std::lock_guard lock(mutex_);
  std::erase_if(subscribers_, [&](const auto& s) { return s.get() == subscriber; });
}

std::vector<std::shared_ptr<LoopSubscriber>> LoopFeed::Snapshot() const {
  std::lock_guard lock(mutex_);
  return subscribers_;
}

void LoopFeed::Publish(const std::vector<LoopRecord>& loops) {
  if (loops.empty()) return;
  for (const std::shared_ptr<LoopSubscriber>& subscriber : Snapshot()) {
    for (const LoopRecord& loop : loops) subscriber->Deliver(loop);
  }
}

void LoopFeed::Close() {
  std::vector<std::shared_ptr<LoopSubscriber>> closing;
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
    closing.swap(subscribers_);
  }
  for (const std::shared_ptr<LoopSubscriber>& subscriber : closing) subscriber->Closed();
}

std::size_t LoopFeed::subscribers() const {
  std::lock_guard lock(mutex_);
  return subscribers_.size();
}

}  // namespace placerec::server
