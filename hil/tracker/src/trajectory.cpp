#include "arkiosk/hil/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <numbers>
#include <random>

#include <nlohmann/json.hpp>

#include "arkiosk/core/file.hpp"

namespace arkiosk::hil {
namespace {

using nlohmann::json;

struct Parser {
  std::string source;
  std::string error;

  bool fail_at(const std::string& where, const std::string& what) {
    if (error.empty()) error = source + ": " + where + ": " + what;
    return false;
  }
  bool number(const json& j, const std::string& where, double& out) {
    if (!j.is_number()) return fail_at(where, "expected a number, found " + j.dump());
    out = j.get<double>();
    if (!std::isfinite(out)) return fail_at(where, "must be finite");
    return true;
  }
  bool vec3(const json& parent, const char* key, const std::string& where, Vec3& out) {
    const auto it = parent.find(key);
    if (it == parent.end()) return fail_at(where + "." + key, "is missing");
    if (!it->is_array() || it->size() != 3)
      return fail_at(where + "." + key, "expected [x, y, z] in metres, found " + it->dump());
    for (int i = 0; i < 3; ++i)
      if (!number((*it)[i], where + "." + key, out[i])) return false;
    return true;
  }
  bool pose(const json& j, const std::string& where, Transform& out) {
    Vec3 p;
    if (!vec3(j, "position", where, p)) return false;
    Quat q = Quat::Identity();
    if (const auto it = j.find("quaternion"); it != j.end()) {
      if (!it->is_array() || it->size() != 4)
        return fail_at(where + ".quaternion", "expected [w, x, y, z], found " + it->dump());
      double c[4];
      for (int i = 0; i < 4; ++i)
        if (!number((*it)[i], where + ".quaternion", c[i])) return false;
      auto unit = normalized_quat(c[0], c[1], c[2], c[3]);
      if (!unit) return fail_at(where + ".quaternion", "has zero length");
      q = *unit;
    }
    out = make_transform(q, p);
    return true;
  }
  bool receiver(const json& root, const char* name, ReceiverMotion& out) {
    const auto it = root.find(name);
    if (it == root.end()) return fail_at(name, "is missing (every receiver needs a motion)");
    const json& j = *it;
    if (!j.is_object()) return fail_at(name, "expected an object");
    const auto type_it = j.find("type");  // value() would throw on a type that is not a string
    const std::string type = type_it != j.end() && type_it->is_string() ? type_it->get<std::string>() : "";
    const std::string where = name;
    if (type == "static") {
      out.type = ReceiverMotion::Type::static_pose;
      Keyframe k;
      if (!pose(j, where, k.pose)) return false;
      out.keys = {k};
    } else if (type == "keyframes") {
      out.type = ReceiverMotion::Type::keyframes;
      const auto keys = j.find("keys");
      if (keys == j.end() || !keys->is_array() || keys->empty())
        return fail_at(where + ".keys", "expected a non-empty array of keyframes");
      for (std::size_t i = 0; i < keys->size(); ++i) {
        const std::string at = where + ".keys[" + std::to_string(i) + "]";
        Keyframe k;
        if (!(*keys)[i].is_object() || !(*keys)[i].contains("t"))
          return fail_at(at, "expected {\"t\": s, \"position\": [...], \"quaternion\": [...]}");
        if (!number((*keys)[i]["t"], at + ".t", k.t) || !pose((*keys)[i], at, k.pose)) return false;
        if (!out.keys.empty() && !(k.t > out.keys.back().t))
          return fail_at(at + ".t", "keyframe times must increase");
        out.keys.push_back(k);
      }
    } else if (type == "pivot") {
      out.type = ReceiverMotion::Type::pivot;
      double amplitude_deg = 0, noise_mm = 0, noise_deg = 0;
      if (!vec3(j, "tip", where, out.tip) || !vec3(j, "tip_offset", where, out.tip_offset))
        return false;
      if (!number(j.value("amplitude_deg", json(30)), where + ".amplitude_deg", amplitude_deg) ||
          !number(j.value("period_s", json(4)), where + ".period_s", out.period_s) ||
          !number(j.value("noise_mm", json(0)), where + ".noise_mm", noise_mm) ||
          !number(j.value("noise_deg", json(0)), where + ".noise_deg", noise_deg))
        return false;
      if (!(out.period_s > 0)) return fail_at(where + ".period_s", "must be positive");
      if (amplitude_deg < 0 || amplitude_deg > 80)
        return fail_at(where + ".amplitude_deg", "must be 0 to 80 degrees");
      if (noise_mm < 0 || noise_deg < 0) return fail_at(where, "noise must not be negative");
      out.amplitude_rad = amplitude_deg * std::numbers::pi / 180.0;
      out.noise_m = noise_mm * 1e-3;
      out.noise_rad = noise_deg * std::numbers::pi / 180.0;
    } else {
      return fail_at(where + ".type", "'" + type + "' is not one of static, keyframes, pivot");
    }
    return true;
  }
};

// Reproducible noise: a generator seeded by the sample time (in us) and a stream id.
Vec3 noise(double t, unsigned stream, double sigma) {
  if (sigma <= 0) return Vec3::Zero();
  std::mt19937_64 rng(static_cast<std::uint64_t>(std::llround(t * 1e6)) * 7919u + stream);
  std::normal_distribution<double> n(0.0, sigma);
  return {n(rng), n(rng), n(rng)};
}

}  // namespace

Transform evaluate(const ReceiverMotion& m, double t, unsigned stream) {
  switch (m.type) {
    case ReceiverMotion::Type::static_pose: return m.keys.front().pose;
    case ReceiverMotion::Type::keyframes: {
      if (t <= m.keys.front().t) return m.keys.front().pose;
      if (t >= m.keys.back().t) return m.keys.back().pose;
      std::size_t i = 1;
      while (m.keys[i].t < t) ++i;
      const Keyframe& a = m.keys[i - 1];
      const Keyframe& b = m.keys[i];
      return interpolate(a.pose, b.pose, (t - a.t) / (b.t - a.t));
    }
    case ReceiverMotion::Type::pivot: {
      // Swing about two axes at incommensurate rates, so every direction is visited.
      const double w = 2.0 * std::numbers::pi / m.period_s;
      Quat r = Quat(Eigen::AngleAxisd(m.amplitude_rad * std::sin(w * t), Vec3::UnitX())) *
               Quat(Eigen::AngleAxisd(m.amplitude_rad * std::cos(0.61 * w * t), Vec3::UnitY()));
      const Vec3 wobble = noise(t, stream * 2 + 1, m.noise_rad);
      if (wobble.norm() > 0) r = r * Quat(Eigen::AngleAxisd(wobble.norm(), wobble.normalized()));
      return make_transform(r, m.tip - r * m.tip_offset + noise(t, stream * 2, m.noise_m));
    }
  }
  return Transform::Identity();
}

ReceiverPoses Trajectory::at(double t) const {
  ReceiverPoses p;
  p.camera = evaluate(camera, t, 0);
  p.object = evaluate(object, t, 1);
  p.pointer = evaluate(pointer, t, 2);
  for (const auto& [from, to] : button) p.pointer_button = p.pointer_button || (t >= from && t < to);
  return p;
}

Result<Trajectory> parse_trajectory(std::string_view text, std::string_view source) {
  const json root = json::parse(text, nullptr, /*allow_exceptions=*/false);
  const std::string where(source);
  if (root.is_discarded() || !root.is_object())
    return fail(Errc::parse, where + ": not a JSON object");
  // value() would throw on a "format" that is not a string (found by fuzz_trajectory).
  if (const auto format = root.find("format");
      format == root.end() || !format->is_string() || format->get<std::string>() != "arkiosk-trajectory")
    return fail(Errc::parse, where + ": \"format\" must be \"arkiosk-trajectory\"");
  const auto version = root.find("version");
  if (version == root.end() || !version->is_number_integer())
    return fail(Errc::parse, where + ": no integer \"version\"");
  if (version->get<std::int64_t>() != kTrajectoryVersion)
    return fail(Errc::version, where + ": trajectory version " + version->dump() +
                                   " is not supported (this build reads version 1)");
  Parser p{where, {}};
  Trajectory out;
  if (!p.receiver(root, "camera", out.camera) || !p.receiver(root, "object", out.object) ||
      !p.receiver(root, "pointer", out.pointer))
    return fail(Errc::invalid_argument, p.error);
  if (const auto b = root.find("button"); b != root.end()) {
    if (!b->is_array()) return fail(Errc::invalid_argument, where + ": button: expected [[from, to], ...]");
    for (const auto& interval : *b) {
      double from = 0, to = 0;
      if (!interval.is_array() || interval.size() != 2 || !p.number(interval[0], "button", from) ||
          !p.number(interval[1], "button", to) || !(to > from))
        return fail(Errc::invalid_argument, where + ": button: each interval is [from, to] with to > from");
      out.button.emplace_back(from, to);
    }
  }
  for (const auto& [key, value] : root.items()) {
    static const char* known[] = {"format", "version", "about", "camera", "object", "pointer", "button"};
    if (std::find(std::begin(known), std::end(known), key) == std::end(known))
      return fail(Errc::invalid_argument, where + ": unknown key '" + key + "'");
  }
  return out;
}

Result<Trajectory> load_trajectory(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return tl::unexpected(text.error());
  return parse_trajectory(*text, path.string());
}

}  // namespace arkiosk::hil
