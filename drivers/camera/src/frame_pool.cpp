#include "frame_pool.hpp"

namespace arkiosk::camera::detail {

FramePool::FramePool(std::size_t buffers, std::size_t bytes) : shared_(std::make_shared<Shared>()) {
  for (std::size_t i = 0; i < buffers; ++i) shared_->free.push_back(std::make_unique<std::vector<std::uint8_t>>(bytes));
}

std::shared_ptr<std::vector<std::uint8_t>> FramePool::acquire() {
  std::unique_ptr<std::vector<std::uint8_t>> buffer;
  {
    std::lock_guard lock(shared_->mutex);
    if (shared_->free.empty()) return nullptr;
    buffer = std::move(shared_->free.back());
    shared_->free.pop_back();
  }
  // The deleter holds the pool's state, so a frame may outlive its source.
  std::weak_ptr<Shared> home = shared_;
  return std::shared_ptr<std::vector<std::uint8_t>>(buffer.release(), [home](std::vector<std::uint8_t>* b) {
    std::unique_ptr<std::vector<std::uint8_t>> owned(b);
    if (auto pool = home.lock()) {
      std::lock_guard lock(pool->mutex);
      pool->free.push_back(std::move(owned));
    }
  });
}

std::size_t FramePool::free_buffers() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->free.size();
}

}  // namespace arkiosk::camera::detail
