#include "arkiosk/hil_camera/target_views.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "arkiosk/core/transform_json.hpp"

namespace arkiosk::hil {

std::optional<Transform> TargetViews::at(double s) const {
  std::optional<Transform> pose;
  for (const TargetView& v : views) {
    if (v.from_s > s) break;
    pose = v.T_camera_target;
  }
  return pose;
}

namespace {

using nlohmann::json;

Result<double> number_at(const json& parent, const char* key, const std::string& where) {
  const auto it = parent.find(key);
  if (it == parent.end()) return fail(Errc::parse, where + "." + key + ": is missing");
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    return fail(Errc::parse, where + "." + key + ": expected a finite number, found " + it->dump());
  }
  return it->get<double>();
}

}  // namespace

Result<TargetViews> load_target_views(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(Errc::io, path.string() + ": cannot open it");
  std::stringstream text;
  text << in.rdbuf();
  return parse_target_views(text.str(), path.string());
}

Result<TargetViews> parse_target_views(std::string_view text, const std::string& name) {
  const json doc = json::parse(text, nullptr, false);
  const auto format = doc.is_object() ? doc.find("format") : doc.end();
  if (!doc.is_object() || format == doc.end() || *format != "arkiosk-target-views") {
    return fail(Errc::parse, name + ": not an arkiosk-target-views file (\"format\": \"arkiosk-target-views\")");
  }
  if (const auto v = doc.find("version"); v == doc.end() || *v != 1) {
    return fail(Errc::version, name + ": version must be 1");
  }

  TargetViews out;
  const auto camera = doc.find("camera");
  if (camera == doc.end() || !camera->is_object()) return fail(Errc::parse, name + ": camera: is missing");
  const std::string at_camera = name + ": camera";
  for (auto [key, field] : {std::pair{"fx", &out.camera.intrinsics.fx}, {"fy", &out.camera.intrinsics.fy},
                            {"cx", &out.camera.intrinsics.cx}, {"cy", &out.camera.intrinsics.cy}}) {
    auto v = number_at(*camera, key, at_camera);
    if (!v) return tl::unexpected(v.error());
    *field = *v;
  }
  auto width = number_at(*camera, "width", at_camera), height = number_at(*camera, "height", at_camera);
  if (!width) return tl::unexpected(width.error());
  if (!height) return tl::unexpected(height.error());
  if (!(*width >= 16 && *width <= 8192 && *height >= 16 && *height <= 8192) || std::floor(*width) != *width ||
      std::floor(*height) != *height) {
    return fail(Errc::parse, at_camera + ": width and height must be whole pixels from 16 to 8192");
  }
  out.camera.size = {static_cast<int>(*width), static_cast<int>(*height)};
  if (const auto board = doc.find("board"); board != doc.end()) {
    const std::string at_board = name + ": board";
    if (!board->is_object()) return fail(Errc::parse, at_board + ": expected an object");
    auto columns = number_at(*board, "columns", at_board), rows = number_at(*board, "rows", at_board);
    auto square = number_at(*board, "square_m", at_board);
    if (!columns) return tl::unexpected(columns.error());
    if (!rows) return tl::unexpected(rows.error());
    if (!square) return tl::unexpected(square.error());
    if (!(*columns >= 2 && *columns <= 64 && *rows >= 2 && *rows <= 64) || std::floor(*columns) != *columns ||
        std::floor(*rows) != *rows) {
      return fail(Errc::parse, at_board + ": columns and rows (inner corners) must be from 2 to 64");
    }
    out.camera.columns = static_cast<int>(*columns);
    out.camera.rows = static_cast<int>(*rows);
    out.camera.square_m = *square;
  }

  const auto views = doc.find("views");
  if (views == doc.end() || !views->is_array() || views->empty()) {
    return fail(Errc::parse, name + ": views: expected a non-empty list");
  }
  for (std::size_t i = 0; i < views->size(); ++i) {
    const json& v = (*views)[i];
    const std::string at = name + ": views[" + std::to_string(i) + "]";
    if (!v.is_object()) return fail(Errc::parse, at + ": expected an object");
    auto from = number_at(v, "from_s", at);
    if (!from) return tl::unexpected(from.error());
    if (*from < 0 || (!out.views.empty() && *from <= out.views.back().from_s)) {
      return fail(Errc::parse, at + ".from_s: must be 0 or more and later than the view before");
    }
    TargetView view{*from, std::nullopt};
    const auto out_of_view = v.find("out_of_view");
    if (out_of_view != v.end() && !out_of_view->is_boolean()) {
      return fail(Errc::parse, at + ".out_of_view: expected true or false");
    }
    if (out_of_view == v.end() || !out_of_view->get<bool>()) {
      const auto pose = v.find("T_camera_target");
      if (pose == v.end()) return fail(Errc::parse, at + ": T_camera_target (or \"out_of_view\": true) is missing");
      auto T = transform_from_json(*pose, at + ".T_camera_target");
      if (!T) return tl::unexpected(T.error());
      if (!(T->translation().z() > 0)) return fail(Errc::parse, at + ".T_camera_target: the board must be in front of the camera (z > 0)");
      view.T_camera_target = *T;
    }
    out.views.push_back(view);
  }
  // The camera's own checks (intrinsics, board) with their messages.
  auto checked = TargetCamera::create([&] {
    TargetCameraOptions o = out.camera;
    o.rate_hz = 0;
    return o;
  }());
  if (!checked) return fail(Errc::parse, name + ": " + checked.error().message);
  return out;
}

}  // namespace arkiosk::hil
