#pragma once
// Runs a producer of items on its own thread up to `depth` items ahead of the consumer,
// in order. The producer is called from that one thread only, so it may keep state (a
// recording, an observation writer); the items come out in the order it made them, so the
// consumer sees the same sequence as with a direct call. An exception in the producer
// reaches the consumer at the item where it happened. The destructor stops and joins.

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

namespace monotag {

template <typename T>
class PrefetchQueue {
 public:
  // `produce` returns nullopt when there is nothing more.
  PrefetchQueue(std::function<std::optional<T>()> produce, int depth)
      : produce_(std::move(produce)), depth_(depth), worker_([this] { Run(); }) {}

  ~PrefetchQueue() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    changed_.notify_all();
    worker_.join();
  }

  PrefetchQueue(const PrefetchQueue&) = delete;
  PrefetchQueue& operator=(const PrefetchQueue&) = delete;

  // The next item, waiting for it if needed; nullopt at the end.
  std::optional<T> Next() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return !items_.empty() || finished_; });
    if (items_.empty()) {
      if (error_) std::rethrow_exception(error_);
      return std::nullopt;
    }
    T item = std::move(items_.front());
    items_.pop_front();
    changed_.notify_all();
    return item;
  }

 private:
  void Run() {
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [this] { return stopping_ || static_cast<int>(items_.size()) < depth_; });
        if (stopping_) break;
      }
      std::optional<T> item;
      try {
        item = produce_();
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
        break;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (!item) break;
      items_.push_back(std::move(*item));
      changed_.notify_all();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
    changed_.notify_all();
  }

  std::function<std::optional<T>()> produce_;
  const int depth_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<T> items_;
  std::exception_ptr error_;
  bool stopping_ = false;
  bool finished_ = false;
  std::thread worker_;  // last: starts after every member above exists
};

}  // namespace monotag
