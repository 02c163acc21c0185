#pragma once
// A fixed set of pixel buffers that frames borrow. A borrowed buffer comes back when the
// last shared_ptr to it is dropped; if the source is gone by then, it is simply freed.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace arkiosk::camera::detail {

class FramePool {
 public:
  FramePool(std::size_t buffers, std::size_t bytes);

  // A free buffer, or null when consumers hold them all.
  std::shared_ptr<std::vector<std::uint8_t>> acquire();
  std::size_t free_buffers() const;

 private:
  struct Shared {
    std::mutex mutex;
    std::vector<std::unique_ptr<std::vector<std::uint8_t>>> free;
  };
  std::shared_ptr<Shared> shared_;
};

}  // namespace arkiosk::camera::detail
