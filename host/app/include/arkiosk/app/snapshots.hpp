#pragma once
// Snapshots: frames of a run kept as PNGs when something happens, so that the paper's
// figures come out of the real appliance (`arkiosk run --snapshot`, which `arkiosk demo`
// uses). Each is asked for as NAME=TRIGGER[+DELAY_S][,wireframe]:
//
//   fig-5.1=3           3 s after the first camera frame
//   fig-6.2=rest+0.5    0.5 s after the dropped objects have all come to rest
//   fig-6.1=blocked+0.3 0.3 s after the pointer's object was first stopped by the real world
//   verdict=verdict+0.5 0.5 s after a field calibration's verdict screen was first shown
//   fig-4.1=2,wireframe the registered real models drawn as a wireframe in that frame
//
// NAME is the file's stem: letters, digits, '.', '-' and '_'. Pure: parsed and scheduled
// here, drawn and written by the appliance.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"

namespace arkiosk::app {

enum class SnapshotTrigger { time, rest, blocked, verdict };

struct SnapshotSpec {
  std::string name;
  SnapshotTrigger trigger = SnapshotTrigger::time;
  double delay_s = 0;  // after the trigger (for time: after the first camera frame)
  bool wireframe = false;
};

// Fails naming the spec and what is wrong with it.
Result<SnapshotSpec> parse_snapshot(std::string_view spec);

// Which snapshots are due, frame by frame. Events come in with their times; a snapshot
// whose trigger never happens is never due.
class SnapshotSchedule {
 public:
  // Fails on a name given twice.
  static Result<SnapshotSchedule> create(std::vector<SnapshotSpec> specs);
  void on_first_frame(TimeNs t_ns) { mark(first_frame_, t_ns); }
  void on_rest(TimeNs t_ns) { mark(rest_, t_ns); }
  void on_blocked(TimeNs t_ns) { mark(blocked_, t_ns); }
  void on_verdict(TimeNs t_ns) { mark(verdict_, t_ns); }
  // The snapshots due at now (each once), in the order asked.
  std::vector<SnapshotSpec> due(TimeNs now_ns);
  // Whether the frame drawn at now_ns is to carry the wireframe (a wireframe snapshot is due).
  bool wireframe_due(TimeNs now_ns) const;
  bool all_taken() const { return taken_.size() == specs_.size(); }
  bool empty() const { return specs_.empty(); }

 private:
  explicit SnapshotSchedule(std::vector<SnapshotSpec> specs) : specs_(std::move(specs)) {}
  static void mark(std::optional<TimeNs>& at, TimeNs t) {
    if (!at) at = t;
  }
  std::optional<TimeNs> when(const SnapshotSpec& s) const;
  std::vector<SnapshotSpec> specs_;
  std::vector<std::string> taken_;
  std::optional<TimeNs> first_frame_, rest_, blocked_, verdict_;
};

}  // namespace arkiosk::app
