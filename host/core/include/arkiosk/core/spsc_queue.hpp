#pragma once
// A bounded queue from one producer thread to one consumer thread, lock-free and
// allocation-free after construction. The tracker's reader thread pushes every pose
// sample; the real-time loop pops them all each period, so each sample is checked. A
// full queue refuses the push (the caller counts the loss) rather than blocking.
#include <atomic>
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>

namespace arkiosk {

template <class T>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "copied without allocation, so trivially copyable");

 public:
  // Holds capacity items; capacity is rounded up to a power of two.
  explicit SpscQueue(std::size_t capacity) {
    std::size_t n = 1;
    while (n < capacity) n <<= 1;
    mask_ = n - 1;
    items_ = std::make_unique<T[]>(n);
  }

  // Producer only: false when full.
  bool push(const T& item) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ > mask_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ > mask_) return false;
    }
    items_[tail & mask_] = item;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer only: false when empty.
  bool pop(T& out) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    out = items_[head & mask_];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  std::size_t capacity() const { return mask_ + 1; }

 private:
  std::size_t mask_ = 0;
  std::unique_ptr<T[]> items_;
  // Each side's index on its own cache line, with its cached copy of the other's.
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_ = 0;  // producer's
  alignas(64) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_ = 0;  // consumer's
};

}  // namespace arkiosk
