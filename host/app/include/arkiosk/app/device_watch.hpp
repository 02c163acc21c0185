#pragma once
// Whether one of the appliance's devices (camera, tracker, buttons) is there, and when to
// look for it again. A kiosk must come up with a device unplugged, say on screen what is
// missing, and pick the device up when it appears, without spinning on a dead one: a
// missing device is tried again every retry interval, never more often.
//
// Pure: time comes in with each call (CLOCK_MONOTONIC), so it is unit-tested by itself.
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/time.hpp"

namespace arkiosk::app {

class DeviceWatch {
 public:
  // `name` is for people ("Tracker"); a retry interval below 10 ms is taken as 10 ms.
  DeviceWatch(std::string name, TimeNs retry_ns);

  // Whether to try to open it now: missing, and never tried or last tried a retry
  // interval ago.
  bool due(TimeNs now_ns) const;
  // It opened (or reported itself connected).
  void up(TimeNs now_ns);
  // An open failed, or it went away: `why` names what was wrong. The next try is one
  // retry interval from now.
  void down(TimeNs now_ns, std::string why);

  bool present() const { return present_; }
  const std::string& name() const { return name_; }
  const std::string& why() const { return why_; }   // the last failure
  std::uint64_t attempts() const { return attempts_; }  // failed tries since it was last up
  std::uint64_t changes() const { return changes_; }    // up <-> down transitions
  TimeNs since_ns() const { return since_ns_; }          // of the current state

 private:
  std::string name_;
  TimeNs retry_ns_;
  bool present_ = false;
  bool tried_ = false;
  TimeNs last_try_ns_ = 0;
  TimeNs since_ns_ = 0;
  std::string why_ = "not opened yet";
  std::uint64_t attempts_ = 0;
  std::uint64_t changes_ = 0;
};

// What the screen says about the missing ones, one line each, in order: "Tracker missing:
// <why>. Retrying." Empty when all are there.
std::vector<std::string> missing_lines(std::span<const DeviceWatch* const> watches);

}  // namespace arkiosk::app
