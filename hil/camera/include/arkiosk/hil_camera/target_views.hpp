#pragma once
// A script for the target camera served to another process (`arkiosk-emulate
// --target-camera FILE`): the pinhole's truth and where the board is from when, so a
// camera-calibration flow through the real `arkiosk run` can be scripted like a
// technician holding the board up view after view. The file:
//   {"format": "arkiosk-target-views", "version": 1,
//    "camera": {"fx": .., "fy": .., "cx": .., "cy": .., "width": .., "height": ..},
//    "board": {"columns": 9, "rows": 6, "square_m": 0.025},          (optional)
//    "views": [{"from_s": 3.0, "T_camera_target": {"translation_m": [..],
//               "quaternion_wxyz": [..]}}, {"from_s": 33.0, "out_of_view": true}, ...]}
// Times count from the emulator's start, in increasing order; before the first view the
// board is out of view.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/hil_camera/target_camera.hpp"

namespace arkiosk::hil {

struct TargetView {
  double from_s = 0;
  std::optional<Transform> T_camera_target;  // none: out of view
};

struct TargetViews {
  TargetCameraOptions camera;
  std::vector<TargetView> views;
  std::optional<Transform> at(double s) const;  // the board's pose s after the start
};

// Fails naming the file, the key and what was expected (parse), or the file (io).
Result<TargetViews> load_target_views(const std::filesystem::path& path);
// The same from text; `name` opens every message.
Result<TargetViews> parse_target_views(std::string_view text, const std::string& name);

}  // namespace arkiosk::hil
