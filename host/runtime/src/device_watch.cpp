#include "arkiosk/runtime/runtime.hpp"

#include <algorithm>

namespace arkiosk::runtime {

DeviceWatch::DeviceWatch(std::string name, TimeNs retry_ns)
    : name_(std::move(name)), retry_ns_(std::max<TimeNs>(retry_ns, 10'000'000)) {}

bool DeviceWatch::due(TimeNs now_ns) const {
  return !present_ && (!tried_ || now_ns - last_try_ns_ >= retry_ns_);
}

void DeviceWatch::up(TimeNs now_ns) {
  if (!present_) {
    ++changes_;
    since_ns_ = now_ns;
  }
  present_ = true;
  tried_ = true;
  last_try_ns_ = now_ns;
  attempts_ = 0;
  why_.clear();
}

void DeviceWatch::down(TimeNs now_ns, std::string why) {
  if (present_ || !tried_) {
    if (present_) ++changes_;
    since_ns_ = now_ns;
  }
  present_ = false;
  tried_ = true;
  last_try_ns_ = now_ns;
  ++attempts_;
  why_ = why.empty() ? std::string("gone") : std::move(why);
}

std::vector<std::string> missing_lines(std::span<const DeviceWatch* const> watches) {
  std::vector<std::string> lines;
  for (const DeviceWatch* w : watches) {
    if (w == nullptr || w->present()) continue;
    std::string why = w->why();
    while (!why.empty() && (why.back() == '.' || why.back() == ' ')) why.pop_back();
    lines.push_back(w->name() + " missing: " + why + ". Retrying.");
  }
  return lines;
}

}  // namespace arkiosk::runtime
