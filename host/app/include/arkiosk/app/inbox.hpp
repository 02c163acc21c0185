#pragma once
// What a driver's thread (the buttons', the tracker's) hands to the app's menu thread:
// pushed one at a time, taken all at once. A mutex suffices here: neither side is the
// real-time loop, which has its own lock-free queue (core/spsc_queue.hpp).
#include <mutex>
#include <utility>
#include <vector>

namespace arkiosk::app {

template <class T>
class Inbox {
 public:
  void push(const T& v) {
    const std::lock_guard lock(mutex_);
    items_.push_back(v);
  }
  std::vector<T> take() {
    const std::lock_guard lock(mutex_);
    return std::exchange(items_, {});
  }

 private:
  std::mutex mutex_;
  std::vector<T> items_;
};

}  // namespace arkiosk::app
