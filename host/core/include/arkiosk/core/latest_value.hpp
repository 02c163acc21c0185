#pragma once
// The newest value from one producer thread to one consumer thread, lock-free and
// wait-free on both sides: a triple buffer. The real-time loop publishes object poses
// at 1 kHz and the render loop takes the newest at display rate; neither ever waits for
// the other, and a value is never read while it is being written.
#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace arkiosk {

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "copied without allocation, so trivially copyable");

 public:
  explicit LatestValue(const T& initial = T{}) { slots_.fill(initial); }

  // Producer only.
  void publish(const T& value) {
    slots_[back_] = value;
    // Hand the written slot over and take the one the consumer is not reading.
    const std::uint8_t previous = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = previous & kIndex;
  }

  // Consumer only: the newest value published; true when it is newer than the last read.
  bool read(T& out) {
    bool fresh = false;
    if (middle_.load(std::memory_order_relaxed) & kFresh) {
      const std::uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
      front_ = previous & kIndex;
      fresh = true;
    }
    out = slots_[front_];
    return fresh;
  }

 private:
  static constexpr std::uint8_t kIndex = 0x3, kFresh = 0x4;
  std::array<T, 3> slots_;
  std::uint8_t back_ = 0;                // the producer's slot
  std::atomic<std::uint8_t> middle_{1};  // the slot in between, and whether it holds news
  std::uint8_t front_ = 2;               // the consumer's slot
};

}  // namespace arkiosk
