#include "arkiosk/render/scene.hpp"

#include <cmath>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "arkiosk/core/file.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/test_hooks.hpp"
#include "arkiosk/core/transform_json.hpp"

namespace arkiosk::render {
namespace {

using nlohmann::json;

Result<double> number(const json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number() || !std::isfinite(it->get<double>())) {
    return fail(Errc::parse, where + ": needs the number '" + key + "'");
  }
  return it->get<double>();
}

Result<Mesh> mesh_of(const json& j, const std::string& where, const std::filesystem::path& base) {
  if (!j.is_object()) return fail(Errc::parse, where + ": expected {\"box\": ...}, {\"sphere\": ...}, {\"obj\": ...} or {\"gltf\": ...}");
  if (j.contains("box")) {
    auto size = vec3_from_json(j["box"], where + ".box");
    if (!size) return tl::unexpected(size.error());
    if (!(size->minCoeff() > 0)) return fail(Errc::parse, where + ".box: sizes must be positive");
    return make_box(*size);
  }
  if (j.contains("sphere")) {
    if (!j["sphere"].is_number() || !(j["sphere"].get<double>() > 0)) {
      return fail(Errc::parse, where + ".sphere: the radius must be a positive number");
    }
    return make_sphere(j["sphere"].get<double>(), 32, 64);
  }
  if (j.contains("parts")) {
    if (!j["parts"].is_array() || j["parts"].empty()) return fail(Errc::parse, where + ".parts: expected a list of parts");
    std::vector<std::pair<Mesh, Transform>> parts;
    for (std::size_t i = 0; i < j["parts"].size(); ++i) {
      const json& part = j["parts"][i];
      const std::string at = where + ".parts[" + std::to_string(i) + "]";
      if (!part.is_object() || part.contains("parts") || part.contains("obj") || part.contains("gltf")) {
        return fail(Errc::parse, at + ": a part is a box or a sphere with an 'at'");
      }
      auto mesh = mesh_of(part, at, base);
      if (!mesh) return tl::unexpected(mesh.error());
      Vec3 offset = Vec3::Zero();
      if (part.contains("at")) {
        auto o = vec3_from_json(part["at"], at + ".at");
        if (!o) return tl::unexpected(o.error());
        offset = *o;
      }
      parts.emplace_back(std::move(*mesh), make_transform(Quat::Identity(), offset));
    }
    return combine(parts);
  }
  if (j.contains("obj")) {
    if (!j["obj"].is_string()) return fail(Errc::parse, where + ".obj: expected a file name");
    double scale = 1.0;
    if (j.contains("units")) {
      const std::string u = j["units"].is_string() ? j["units"].get<std::string>() : "";
      if (u == "mm") scale = 1e-3;
      else if (u != "m") return fail(Errc::parse, where + ".units: must be \"m\" or \"mm\"");
    }
    // The scene entry in the message, not only the mesh file: an absolute path leaves the
    // scene's folder out of the file's name (found by fuzz_render_files).
    auto mesh = load_obj(base / j["obj"].get<std::string>(), scale);
    if (!mesh) return fail(mesh.error().code, where + ".obj: " + mesh.error().message);
    return mesh;
  }
  return fail(Errc::parse, where + ": expected {\"box\": ...}, {\"sphere\": ...}, {\"obj\": ...}, {\"gltf\": ...} or {\"parts\": ...}");
}

// {"gltf": "file.glb"}: the geometry into the object's mesh, the look beside it. What
// the file holds but arkiosk leaves out is logged, once, at load.
Status gltf_into(const json& j, const std::string& where, const std::filesystem::path& base, SceneObject& s) {
  if (!j["gltf"].is_string()) return fail(Errc::parse, where + ".gltf: expected a file name");
  auto model = load_gltf(base / j["gltf"].get<std::string>());
  if (!model) return fail(model.error().code, where + ".gltf: " + model.error().message);
  for (const std::string& note : model->notes) logger("render")->info("{}: {}", where, note);
  s.mesh = std::move(model->mesh);
  s.look = std::make_shared<const PbrLook>(std::move(model->look));
  return {};
}

Result<std::vector<SceneObject>> objects_of(const json& doc, const char* key, const std::string& source,
                                            const std::filesystem::path& base) {
  std::vector<SceneObject> out;
  if (!doc.contains(key)) return out;
  if (!doc[key].is_array()) return fail(Errc::parse, source + ": '" + key + "' must be a list");
  for (std::size_t i = 0; i < doc[key].size(); ++i) {
    const json& o = doc[key][i];
    const std::string where = source + ": " + key + "[" + std::to_string(i) + "]";
    if (!o.is_object() || !o.contains("mesh") || !o.contains("pose_in_world")) {
      return fail(Errc::parse, where + ": needs 'mesh' and 'pose_in_world'");
    }
    auto pose = transform_from_json(o["pose_in_world"], where + ".pose_in_world");
    if (!pose) return tl::unexpected(pose.error());
    SceneObject s{"", {}, *pose, Vec3(0.8, 0.8, 0.8), Material::plain, std::nullopt, nullptr};
    if (o["mesh"].is_object() && o["mesh"].contains("gltf")) {
      if (auto ok = gltf_into(o["mesh"], where + ".mesh", base, s); !ok) return tl::unexpected(ok.error());
    } else {
      auto mesh = mesh_of(o["mesh"], where + ".mesh", base);
      if (!mesh) return tl::unexpected(mesh.error());
      s.mesh = std::move(*mesh);
    }
    if (o.contains("name")) {
      if (!o["name"].is_string()) return fail(Errc::parse, where + ".name: expected a string");
      s.name = o["name"].get<std::string>();
    }
    if (o.contains("material")) {
      auto m = material_from_name(o["material"].is_string() ? o["material"].get<std::string>() : "");
      if (!m) return fail(Errc::parse, where + ".material: " + m.error().message);
      s.material = *m;
    }
    if (o.contains("colour")) {
      auto c = vec3_from_json(o["colour"], where + ".colour");
      if (!c) return tl::unexpected(c.error());
      s.colour = c->cwiseMax(0.0).cwiseMin(1.0);
    }
    if (o.contains("tracked_by")) {
      // Only a real object can carry a receiver: a virtual one moves by the pointer.
      const json& t = o["tracked_by"];
      const std::string at = where + ".tracked_by";
      if (std::string_view(key) != "real") return fail(Errc::parse, at + ": only a real object can carry a receiver");
      if (!t.is_object() || !t.contains("receiver") || !t["receiver"].is_string() ||
          t["receiver"].get<std::string>() != "object" || !t.contains("object_in_receiver")) {
        return fail(Errc::parse, at + R"(: expected {"receiver": "object", "object_in_receiver": TRANSFORM})");
      }
      auto mount = transform_from_json(t["object_in_receiver"], at + ".object_in_receiver");
      if (!mount) return tl::unexpected(mount.error());
      s.T_rcv_object = *mount;
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

Result<Scene> parse_scene(std::string_view text, std::string_view source_name,
                          const std::filesystem::path& base) {
  const std::string source(source_name);
  const json doc = json::parse(text, nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return fail(Errc::parse, source + ": not a JSON object");
  if (!doc.contains("arkiosk_scene") || !doc["arkiosk_scene"].is_number_integer()) {
    return fail(Errc::parse, source + ": not an arkiosk scene (no \"arkiosk_scene\": version)");
  }
  if (doc["arkiosk_scene"].get<std::int64_t>() != Scene::kVersion) {
    return fail(Errc::version, source + ": scene version " + doc["arkiosk_scene"].dump() +
                                   " is not supported; this build reads version 1");
  }
  Scene scene;
  if (!doc.contains("camera") || !doc["camera"].is_object()) return fail(Errc::parse, source + ": needs a 'camera'");
  const json& cam = doc["camera"];
  const std::string where = source + ": camera";
  double* fields[] = {&scene.intrinsics.fx, &scene.intrinsics.fy, &scene.intrinsics.cx, &scene.intrinsics.cy};
  const char* names[] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    auto v = number(cam, names[i], where);
    if (!v) return tl::unexpected(v.error());
    *fields[i] = *v;
  }
  for (auto [key, field] : {std::pair{"width", &scene.size.width}, std::pair{"height", &scene.size.height}}) {
    if (!cam.contains(key) || !cam[key].is_number_integer() || cam[key].get<std::int64_t>() <= 0 ||
        cam[key].get<std::int64_t>() > 8192) {
      return fail(Errc::parse, where + ": '" + key + "' must be an integer from 1 to 8192");
    }
    *field = static_cast<int>(cam[key].get<std::int64_t>());
  }
  if (auto ok = check_intrinsics(scene.intrinsics, scene.size, where); !ok) return tl::unexpected(ok.error());
  if (cam.contains("pose_in_world")) {
    auto pose = transform_from_json(cam["pose_in_world"], where + ".pose_in_world");
    if (!pose) return tl::unexpected(pose.error());
    scene.T_world_camera = *pose;
  }
  if (doc.contains("clip")) {
    auto n = number(doc["clip"], "near_m", source + ": clip");
    auto f = number(doc["clip"], "far_m", source + ": clip");
    if (!n || !f) return tl::unexpected(!n ? n.error() : f.error());
    if (!(*n > 0 && *n < *f)) return fail(Errc::parse, source + ": clip: need 0 < near_m < far_m");
    scene.clip = {*n, *f};
  }
  for (auto [key, field] : {std::pair{"video", &scene.video}, std::pair{"depth_map", &scene.depth_map}}) {
    if (!doc.contains(key)) continue;
    if (!doc[key].is_string()) return fail(Errc::parse, source + ": '" + key + "' must be a file name");
    *field = base / doc[key].get<std::string>();
  }
  auto real = objects_of(doc, "real", source, base);
  if (!real) return tl::unexpected(real.error());
  scene.real = std::move(*real);
  auto virt = objects_of(doc, "virtual", source, base);
  if (!virt) return tl::unexpected(virt.error());
  scene.virtual_objects = std::move(*virt);
  if (doc.contains("landmarks")) {
    const json& list = doc["landmarks"];
    if (!list.is_array()) return fail(Errc::parse, source + ": 'landmarks' must be a list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = source + ": landmarks[" + std::to_string(i) + "]";
      if (!list[i].is_object() || !list[i].contains("name") || !list[i]["name"].is_string() || !list[i].contains("world")) {
        return fail(Errc::parse, at + ": needs a 'name' and a 'world' point");
      }
      auto p = vec3_from_json(list[i]["world"], at + ".world");
      if (!p) return tl::unexpected(p.error());
      scene.landmarks.push_back({list[i]["name"].get<std::string>(), *p});
    }
  }
  if (doc.contains("trajectories")) {
    const json& t = doc["trajectories"];
    if (!t.is_object()) return fail(Errc::parse, source + ": 'trajectories' must map names to files");
    for (const auto& [name, file] : t.items()) {
      if (!file.is_string()) return fail(Errc::parse, source + ": trajectories." + name + " must be a file name");
      scene.trajectories.emplace_back(name, base / file.get<std::string>());
    }
  }
  if (doc.contains("rig")) {
    const json& r = doc["rig"];
    const std::string at = source + ": rig";
    if (!r.is_object() || !r.contains("tracker_in_world") || !r.contains("camera_in_receiver") ||
        !r.contains("trajectory") || !r["trajectory"].is_string()) {
      return fail(Errc::parse, at + ": needs 'tracker_in_world', 'camera_in_receiver' and a 'trajectory' file");
    }
    auto world_tracker = transform_from_json(r["tracker_in_world"], at + ".tracker_in_world");
    if (!world_tracker) return tl::unexpected(world_tracker.error());
    auto rcv_camera = transform_from_json(r["camera_in_receiver"], at + ".camera_in_receiver");
    if (!rcv_camera) return tl::unexpected(rcv_camera.error());
    scene.rig = TrackerRig{*world_tracker, *rcv_camera, base / r["trajectory"].get<std::string>()};
  }
  for (const SceneObject& o : scene.real) {
    if (o.T_rcv_object && !scene.rig) {
      return fail(Errc::parse, source + ": real object '" + o.name +
                                   "' is tracked_by the object receiver, but the scene has no 'rig' (where the tracker is)");
    }
  }
  return scene;
}

Result<Scene> load_scene(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return tl::unexpected(text.error());
  return parse_scene(*text, path.string(), path.parent_path());
}

Result<Scene> load_named_scene(const std::string& name, const std::filesystem::path& fallback_dir) {
  namespace fs = std::filesystem;
  if (fs::exists(name) || name.find('/') != std::string::npos || fs::path(name).has_extension()) {
    return load_scene(name);
  }
  std::vector<fs::path> dirs;
  if constexpr (kTestHooks) {
    if (const char* env = std::getenv("ARKIOSK_SCENES")) dirs.emplace_back(env);
  }
  dirs.emplace_back("/usr/share/arkiosk/scenes");
  if (!fallback_dir.empty()) dirs.push_back(fallback_dir);
  std::string searched;
  for (const fs::path& dir : dirs) {
    if (fs::exists(dir / (name + ".json"))) return load_scene(dir / (name + ".json"));
    searched += (searched.empty() ? "" : ", ") + dir.string();
  }
  return fail(Errc::not_found,
              "no scene '" + name + "': not a file, and not a scene name (table, doorway, wall, carry) in " + searched);
}

}  // namespace arkiosk::render
