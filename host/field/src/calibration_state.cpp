#include "arkiosk/field/field.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "arkiosk/calib/stored.hpp"

namespace arkiosk::field {

Intrinsics nominal_intrinsics(ImageSize size, double hfov_deg) {
  Intrinsics k;
  k.fx = k.fy = 0.5 * size.width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180.0);
  k.cx = 0.5 * (size.width - 1);
  k.cy = 0.5 * (size.height - 1);
  return k;
}

namespace {

// "not calibrated" for a missing document; its error for one that cannot be read.
std::string why_not(const StateStore& store, std::string_view name, const Error& e) {
  return store.exists(name) ? fmt::format("unreadable ({})", e.message) : std::string("not calibrated");
}

// A document is worth setting aside when it is there but its content is bad; not when it
// is missing, unreadable for the OS or refused for its permissions.
bool unusable(const Error& e) {
  return e.code == Errc::parse || e.code == Errc::invalid_argument || e.code == Errc::version;
}

// Runs `load`; while the document is there but unusable, sets it aside (its last good
// version comes back in its place) and loads again.
template <class Load>
auto load_recovering(const StateStore& store, std::string_view name, std::string_view kind, Load load,
                     std::vector<CalibrationState::Incident>& incidents) {
  auto loaded = load();
  for (int tries = 0; tries < 2 && !loaded && unusable(loaded.error()) && store.exists(name); ++tries) {
    auto aside = store.set_aside(name, kind);
    CalibrationState::Incident incident;
    incident.log = fmt::format("{}.json was unusable ({}): {}", name, loaded.error().message,
                               aside ? *aside : "it could not be set aside: " + aside.error().message);
    if (!aside) {
      incident.screen = fmt::format("{}.json is unusable and could not be set aside", name);
      incidents.push_back(std::move(incident));
      break;
    }
    loaded = load();
    incident.screen = fmt::format("{}.json was unusable: set aside, {}", name,
                                  loaded ? "its last good version in use" : "no good version to use");
    incidents.push_back(std::move(incident));
  }
  return loaded;
}

// Each item from the store, else what stands in for it; 1 when it came from the store.
// The intrinsics: stored for this image size, else the scene's camera, else nominal.
int restore_camera(CalibrationState& c, const StateStore& store, const render::Scene& scene, ImageSize size,
                   double hfov_deg) {
  const bool scene_size = scene.size.width == size.width && scene.size.height == size.height;
  if (auto cam = load_recovering(store, calib::kCameraState, "camera_calibration", [&] { return calib::load_camera(store); }, c.incidents);
      cam && cam->size.width == size.width && cam->size.height == size.height) {
    c.intrinsics = cam->intrinsics;
    c.notes.push_back(fmt::format("camera: stored (fx {:.1f}, fy {:.1f} px)", c.intrinsics.fx, c.intrinsics.fy));
    c.sources["camera"] = "stored";
    return 1;
  } else {
    const std::string why = cam ? fmt::format("stored for {}x{}, not {}x{}", cam->size.width, cam->size.height,
                                              size.width, size.height)
                                : why_not(store, calib::kCameraState, cam.error());
    c.intrinsics = scene_size ? scene.intrinsics : nominal_intrinsics(size, hfov_deg);
    c.notes.push_back(fmt::format("camera: {}; using {}", why, scene_size ? "the scene's camera" : "nominal intrinsics"));
    c.sources["camera"] = scene_size ? "scene" : "nominal";
  }
  return 0;
}

// The tracker in the world.
int restore_tracker(CalibrationState& c, const StateStore& store, const render::Scene& scene) {
  if (auto T = load_recovering(store, calib::kTrackerToWorldState, calib::kTrackerToWorldState,
                               [&] { return calib::load_transform(store, calib::kTrackerToWorldState); }, c.incidents)) {
    c.T_world_tracker = *T;
    c.notes.push_back("tracker in the world: stored");
    c.sources["tracker_to_world"] = "stored";
    return 1;
  } else {
    if (scene.rig) c.T_world_tracker = scene.rig->T_world_tracker;
    c.notes.push_back(fmt::format("tracker in the world: {}; using {}", why_not(store, calib::kTrackerToWorldState, T.error()),
                                  scene.rig ? "the scene's rig" : "the world's frame"));
    c.sources["tracker_to_world"] = scene.rig ? "scene" : "world";
  }
  return 0;
}

// The camera's mount on its receiver.
int restore_mount(CalibrationState& c, const StateStore& store, const render::Scene& scene) {
  if (auto T = load_recovering(store, calib::kCameraMountState, calib::kCameraMountState,
                               [&] { return calib::load_transform(store, calib::kCameraMountState); }, c.incidents)) {
    c.T_rcv_camera = *T;
    c.notes.push_back("camera mount: stored");
    c.sources["camera_mount"] = "stored";
    return 1;
  } else {
    if (scene.rig) c.T_rcv_camera = scene.rig->T_rcv_camera;
    c.notes.push_back(fmt::format("camera mount: {}; {}", why_not(store, calib::kCameraMountState, T.error()),
                                  scene.rig ? "using the scene's rig" : "the camera stands at the scene's pose"));
    c.sources["camera_mount"] = scene.rig ? "scene" : "none";
  }
  return 0;
}

// The pointer's tip.
int restore_pointer(CalibrationState& c, const StateStore& store) {
  if (auto tip = load_recovering(store, calib::kPointerState, "pointer_calibration",
                                 [&] { return calib::load_pointer_tip(store); }, c.incidents)) {
    c.tip_in_receiver = *tip;
    c.notes.push_back(fmt::format("pointer: stored (tip {:.1f} mm from the receiver)", 1e3 * tip->norm()));
    c.sources["pointer"] = "stored";
    return 1;
  } else {
    c.notes.push_back(fmt::format("pointer: {}; manipulation off", why_not(store, calib::kPointerState, tip.error())));
    c.sources["pointer"] = "none";
  }
  return 0;
}

// The registered object: the one its document names, else `object`.
int restore_object(CalibrationState& c, const StateStore& store, const render::Scene& scene,
                   const std::string& object) {
  for (const auto& o : scene.real) c.T_world_real.push_back(o.T_world_object);
  c.sources["object"] = "scene";
  auto T = load_recovering(store, calib::kObjectState, "object_registration",
                           [&] { return calib::load_transform(store, calib::kObjectState); }, c.incidents);
  auto doc = store.load(calib::kObjectState, "object_registration");
  if (doc && T) {
    std::string name = object;
    if (auto it = doc->data.find("quality"); it != doc->data.end() && it->is_object() && it->contains("object") &&
                                              (*it)["object"].is_string())
      name = (*it)["object"].get<std::string>();
    std::size_t i = 0;
    while (i < scene.real.size() && !(name.empty() || scene.real[i].name == name)) ++i;
    if (i < scene.real.size()) {
      c.T_world_real[i] = *T;
      c.notes.push_back(fmt::format("{}: registered (stored)", scene.real[i].name));
      c.sources["object"] = "stored";
      return 1;
    } else {
      c.notes.push_back(fmt::format("object registration: stored for '{}', which the scene does not have; using "
                                    "the scene's poses", name));
    }
  } else {
    c.notes.push_back(fmt::format("object registration: {}; using the scene's poses",
                                  why_not(store, calib::kObjectState, doc ? T.error() : doc.error())));
  }
  return 0;
}

}  // namespace

CalibrationState restore_calibration(const StateStore& store, const render::Scene& scene, ImageSize size,
                                     double hfov_deg, const std::string& object) {
  CalibrationState c;
  int stored = restore_camera(c, store, scene, size, hfov_deg);  // in this order: the notes are read in it
  stored += restore_tracker(c, store, scene);
  stored += restore_mount(c, store, scene);
  stored += restore_pointer(c, store);
  stored += restore_object(c, store, scene, object);
  c.all_stored = stored == 5;
  return c;
}

}  // namespace arkiosk::field
