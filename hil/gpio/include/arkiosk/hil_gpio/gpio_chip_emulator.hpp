#pragma once
// The emulated GPIO chip: /dev/gpiochip0 served by umockdev in this process, so that the
// real libgpiod (and drivers/gpio above it) runs against it. It answers both of the
// kernel's character-device ABIs, so libgpiod 1 and 2 both run on it:
// - v1: chip and line info, both-edge event requests (gpioevent_data), line values;
// - v2: line info and its watch (gpio_v2_line_info_changed read from the chip fd), line
//   requests of one or more lines with flags and debounce attributes, their values and
//   new configurations, and gpio_v2_line_event with the request's and the line's
//   sequence numbers, from a queue of the kernel's size that drops its oldest when full.
// Events come with kernel-style CLOCK_MONOTONIC stamps (REALTIME when a v2 request asks).
// Buttons are pressed by script, with their timing and contact bounce. The lines are
// inputs: an output request is refused (EPERM), and debounce is recorded, not applied.
//
// In one process only (notes/hil-umockdev.md): an event request returns a new fd, which
// umockdev cannot pass between processes. The process must run under umockdev's preload
// (umockdev-wrapper); start() says so otherwise.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk::hil {

struct GpioChipOptions {
  std::string name = "gpiochip0";
  std::string label = "arkiosk-emulated";
  std::vector<std::string> line_names = {"BTN_UP", "BTN_DOWN", "BTN_OK", "BTN_BACK"};
  bool idle_high = true;  // buttons to ground with pull-ups: a press pulls its line low
};

// A press of one line, relative to when play() is called.
struct ScriptedPress {
  unsigned line = 0;
  double at_ms = 0.0;        // the contact first closes
  double hold_ms = 100.0;    // from the first close to the first open
  double bounce_ms = 0.0;    // the contact chatters this long on closing and on opening
  double bounce_step_ms = 0.25;  // one chatter edge every this much
};

// One level change of scripted presses, at its time (CLOCK_MONOTONIC ns).
struct ScriptedEdge {
  TimeNs t = 0;
  unsigned line = 0;
  bool high = false;
};
// The level changes that play these presses from `start`, in time order: each closes
// at at_ms and opens hold_ms later, chattering bounce_ms at each end. The emulated chip
// plays them; so does the CP2112 of the VM stage (arkiosk-usbip buttons).
std::vector<ScriptedEdge> press_edges(const std::vector<ScriptedPress>& presses, TimeNs start, bool idle_high);

struct GpioChipCounters {
  std::uint64_t edges = 0;         // level changes made (bounce included)
  std::uint64_t events_queued = 0; // edge events handed to a requesting client
  std::uint64_t requests = 0;      // event requests granted (v1 and v2)
  std::uint64_t events_dropped = 0; // the oldest event, dropped from a full queue
};

class GpioChipEmulator {
 public:
  static Result<std::unique_ptr<GpioChipEmulator>> start(GpioChipOptions options = {});
  ~GpioChipEmulator();
  GpioChipEmulator(const GpioChipEmulator&) = delete;
  GpioChipEmulator& operator=(const GpioChipEmulator&) = delete;

  // Sets a line's physical level now (an edge event when it changes and is watched).
  void set_level(unsigned line, bool high);
  bool level(unsigned line) const;
  // Plays the presses on a thread of its own, each edge stamped with its time; returns
  // at once. Each burst of edges (a bounce) is queued whole when its last edge is due,
  // so a late script thread never hands a reader half a bounce. A new play() waits for
  // the previous script to finish first.
  void play(std::vector<ScriptedPress> presses);
  void wait_until_played();
  GpioChipCounters counters() const;
  std::string root_dir() const;

  struct Impl;

 private:
  explicit GpioChipEmulator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace arkiosk::hil
