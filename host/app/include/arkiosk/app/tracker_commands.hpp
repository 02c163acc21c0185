#pragma once
// `arkiosk tracker list | info | stream | record`: the tracker driver from the command line.
// JSON on stdout, messages on stderr; exit 0 ok, 1 failed.
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "arkiosk/app/calibration_commands.hpp"  // Action

namespace arkiosk::app {

int tracker_list();
int tracker_info(const std::string& serial);

struct StreamRequest {
  std::string serial;
  double seconds = 5.0;
  unsigned rate_hz = 1000;
  bool json_samples = false;  // one JSON line per report before the summary
  std::string replay;         // a recording to play instead of the device
  std::string record;         // a file to record the stream into
};
// Streams (and, with request.record, records) for request.seconds; prints statistics.
int tracker_stream(const StreamRequest& request);

// list, info, stream and record under `tracker`.
void add_tracker_commands(CLI::App& tracker, const std::function<void(CLI::App*, Action)>& set_action);

}  // namespace arkiosk::app
