// The appliance's frame: the camera's image, the registered real models as occluders
// (model-based) or their depth map re-rendered from this frame's pose (depth-based), the
// virtual objects, then the HUD (the target's corners, the landmark to touch, the red
// band of what is missing) and the field menu over it all.
#include "appliance.hpp"

#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "arkiosk/core/event_log.hpp"
#include "arkiosk/core/log.hpp"
#include "arkiosk/core/transform_json.hpp"
#include "arkiosk/render/model_depth_source.hpp"

namespace arkiosk::runtime {
namespace {

auto log() { return logger("run"); }

// A hollow square 2 `half` wide around `centre`, its lines `t` wide.
void ring(render::TextOverlay& overlay, const Vec2& centre, double half, double t, const render::Colour& colour) {
  overlay.fill({centre.x() - half, centre.y() - half, 2 * half, t}, colour);
  overlay.fill({centre.x() - half, centre.y() + half - t, 2 * half, t}, colour);
  overlay.fill({centre.x() - half, centre.y() - half, t, 2 * half}, colour);
  overlay.fill({centre.x() + half - t, centre.y() - half, t, 2 * half}, colour);
}

}  // namespace

Status Appliance::create_frame_resources() {
  auto drawing = field::MenuDrawing::create(size_);
  if (!drawing) return tl::unexpected(drawing.error());
  frame_.drawing = std::move(*drawing);
  auto overlay = render::TextOverlay::create(size_);
  if (!overlay) return tl::unexpected(overlay.error());
  frame_.overlay = std::move(*overlay);
  auto font = frame_.overlay->add_font({render::default_bold_font(), std::max(12.0, size_.height / 32.0)});
  if (!font) return tl::unexpected(font.error());
  frame_.banner_font = *font;
  return {};
}

// The compositor at the calibration's intrinsics, with every object's mesh.
Status Appliance::add_meshes() {
  const Intrinsics& intrinsics = world_.calibration.intrinsics;
  auto compositor = render::Compositor::create(intrinsics, size_, {s_.render_near_m, s_.render_far_m});
  if (!compositor) return tl::unexpected(compositor.error());
  frame_.compositor = std::move(*compositor);
  frame_.light = render::LightEstimator({s_.light_time_constant_s});
  frame_.real_meshes.clear();
  frame_.virtual_meshes.clear();
  for (const auto& o : world_.scene.real) frame_.real_meshes.push_back(frame_.compositor->add_mesh(o.mesh));
  for (const auto& o : world_.scene.virtual_objects)
    frame_.virtual_meshes.push_back(frame_.compositor->add_mesh(o.mesh, o.look.get()));
  auto model = CameraModel::create(intrinsics, size_);
  if (!model) return tl::unexpected(model.error());
  frame_.model.emplace(*model);
  return {};
}

// The compositor's frame: the configured modes, the objects where they are now.
render::Frame Appliance::frame_of(const field::MenuView& view, const Transform& T_camera_world, TimeNs now) {
  render::Frame f;
  const bool kiosk = running_the_kiosk();
  f.occlusion = kiosk ? occlusion_ : render::Occlusion::none;
  f.mode = kiosk ? output_ : render::OutputMode::composite;
  f.edges = s_.render_edges;
  f.depth_bias_per_m = s_.render_depth_bias_per_m;
  f.soft.ramp_fraction = s_.render_soft_ramp;
  f.shadows.enabled = s_.render_shadows;
  f.shadows.opacity = s_.render_shadow_opacity;
  if (dev_.latest) f.video = dev_.latest->image;
  const auto& scene = world_.scene;
  for (std::size_t i = 0; kiosk && i < world_.registered.real.size(); ++i) {
    const auto& o = world_.registered.real[i];
    f.real.push_back({frame_.real_meshes[i], T_camera_world * world_.T_world_real[i], o.colour, false, o.material});
  }
  for (std::size_t i = 0; kiosk && i < scene.virtual_objects.size(); ++i) {
    const auto& o = scene.virtual_objects[i];
    f.virtual_objects.push_back({frame_.virtual_meshes[i], T_camera_world * world_.T_world_virtual[i], o.colour,
                                 s_.render_show_bounds, o.material});
  }
  if (kiosk && world_.interaction) {
    // The pointer's object where it will be when this frame is on screen, and again from
    // a pose sampled just before the virtual pass.
    const TimeNs at = frame_.from_start.at(frame_.started_ns);
    f.virtual_objects[world_.manipulated].T_camera_object =
        T_camera_world * pointer_object_at(world_.pointer_pose, at);
    f.before_virtual = [this, T_camera_world](std::vector<render::Instance>& v) {
      sample_pointer_late(v, T_camera_world);
    };
  }
  f.lighting = lighting_of(f, T_camera_world);
  f.wireframe_real = kiosk && (s_.render_wireframe_real || snapshots_->wireframe_due(now));
  // The registration's verdict: the proposed pose of the object as lines over the video.
  const auto proposed = field_->proposed_object();
  const auto* object = real_object(scene, s_.world_object);
  if (view.overlay == field::Overlay::wireframe && scene_camera_ && proposed && object) {
    const std::size_t k = static_cast<std::size_t>(object - scene.real.data());
    f.real = {{frame_.real_meshes[k], T_camera_world * *proposed, object->colour, false, object->material}};
    f.wireframe_real = true;
    f.occlusion = kiosk ? render::Occlusion::model : render::Occlusion::none;
  }
  return f;
}

// The room's light turned to the camera, fixed by configuration or estimated from the
// newest camera frame (once a frame, leaving out what the virtual objects will cover).
render::Lighting Appliance::lighting_of(const render::Frame& f, const Transform& T_camera_world) {
  const render::Lighting room = render::room_lighting(T_camera_world.linear());
  const render::Lighting fixed = render::fixed_light(room, s_.light_intensity, s_.light_temperature_k);
  if (!s_.light_estimate) return fixed;
  if (dev_.latest && dev_.camera_frames != frame_.light_frame && dev_.latest->image.planes[0].data != nullptr) {
    frame_.light_frame = dev_.camera_frames;
    const render::ImageRect covered = frame_.compositor->footprint(f.virtual_objects, 8);
    if (auto sample = render::measure_light(dev_.latest->image, {&covered, 1})) frame_.light.add(*sample, dev_.latest->t_ns);
  }
  return frame_.light.has_estimate() ? frame_.light.apply(room) : fixed;
}

Transform Appliance::pointer_object_at(const control::ObjectPose& pose, TimeNs at_ns) const {
  return control::predict_object_pose(pose, dev_.tracker->history(tracker::Receiver::pointer),
                                      world_.calibration.T_world_tracker, at_ns);
}

void Appliance::sample_pointer_late(std::vector<render::Instance>& v, const Transform& T_camera_world) {
  frame_.late_sample_ns = monotonic_ns();
  control::ObjectPose pose;
  if (world_.interaction->loop->latest(pose)) took_pointer_pose(pose, frame_.late_sample_ns);
  const TimeNs at = frame_.from_late.at(frame_.late_sample_ns);
  v[world_.manipulated].T_camera_object = T_camera_world * pointer_object_at(world_.pointer_pose, at);
}

Status Appliance::draw(TimeNs now) {
  frame_.started_ns = monotonic_ns();
  frame_.late_sample_ns = 0;
  place_objects(now);
  const Transform T_camera_world = world_.T_world_camera.inverse();
  const field::MenuView view = menu_->view();
  if (view.screen == field::Screen::verdict) snapshots_->on_verdict(now);
  menu_events_.on_view(view, frames_);
  render::Frame f = frame_of(view, T_camera_world, now);
  if (f.occlusion == render::Occlusion::depth) {
    // The paper's depth map of the registered models, re-rendered from this frame's pose:
    // one seen from elsewhere would hide the wrong pixels once the camera moves.
    auto depth = render::artificial_depth_map(*frame_.compositor, f.real);
    if (!depth) return tl::unexpected(depth.error());
    frame_.occlusion_depth = std::move(*depth);
    f.depth = &frame_.occlusion_depth;
  }
  if (auto ok = frame_.compositor->render(f); !ok) return ok;
  if (const render::VideoPathStats& vp = frame_.compositor->video_path(); vp.refused > 0 && !frame_.import_refusal_told) {
    frame_.import_refusal_told = true;  // once: each refused buffer is uploaded from then on
    log()->warn("camera frames are copied to the GPU: {}", vp.refusal);
    emit_event("camera_frames_copied", {{"reason", vp.refusal}, {"frame", frames_}});
  }
  draw_markers(view, T_camera_world);
  const std::vector<std::string> lines = banner_lines(now);
  draw_banner(lines);
  const unsigned fb = frame_.compositor->framebuffer();
  if (auto ok = frame_.overlay->draw(fb); !ok) return ok;
  if (auto ok = frame_.drawing->draw(view, fb); !ok) return ok;
  take_snapshots(now);
  if (auto ok = frame_.screen->display->present(fb, size_); !ok) return ok;
  const TimeNs presented = monotonic_ns();
  frame_.from_start.presented(frame_.started_ns, presented);
  if (frame_.late_sample_ns > 0) frame_.from_late.presented(frame_.late_sample_ns, presented);
  // What this frame showed and when its inputs were measured: the camera frame's capture
  // time, and the camera pose's (the capture time, less how far it was predicted). Built
  // only when a stream is open: this runs every frame.
  const auto& latest = dev_.latest;
  if (events_open())
    emit_event("frame_presented",
               {{"frame", frames_},
                {"capture_ns", latest ? nlohmann::json(latest->t_ns) : nlohmann::json()},
                {"camera_pose", world_.camera_tracked ? "tracked" : "scene"},
                {"pose_ns", latest && world_.camera_tracked ? nlohmann::json(latest->t_ns - world_.camera_ahead_ns)
                                                            : nlohmann::json()},
                {"menu", to_string(view.screen)},
                {"banner", lines}});
  return {};
}

// The camera flow's detected corners, and a ring around the landmark to touch.
void Appliance::draw_markers(const field::MenuView& view, const Transform& T_camera_world) {
  render::TextOverlay& overlay = *frame_.overlay;
  const double half = std::max(3.0, size_.height / 240.0);
  for (const Vec2& corner : field_->target_corners())
    overlay.fill({corner.x() - half, corner.y() - half, 2 * half, 2 * half}, {0.1f, 1.0f, 0.2f, 0.9f});
  const auto& landmarks = world_.scene.landmarks;
  if (view.overlay != field::Overlay::landmark || !scene_camera_ || view.landmark < 0 ||
      view.landmark >= static_cast<int>(landmarks.size()))
    return;
  const Vec3 p = T_camera_world * landmarks[static_cast<std::size_t>(view.landmark)].p_world;
  if (auto px = frame_.model->project(p))
    ring(overlay, *px, size_.height / 40.0, std::max(2.0, size_.height / 360.0), {1.0f, 0.75f, 0.1f, 1.0f});
}

// What is missing, a stalled camera, and calibration documents set aside lately.
std::vector<std::string> Appliance::banner_lines(TimeNs now) {
  const DeviceWatch* watches[] = {&dev_.camera_watch, &dev_.tracker_watch, &dev_.buttons_watch};
  auto lines = missing_lines(watches);
  if (dev_.camera_stalled)
    lines.insert(lines.begin(), fmt::format("Camera stalled: no frame for {:.1f} s",
                                            1e-9 * static_cast<double>(now - dev_.last_frame_ns)));
  if (now < world_.incidents_until_ns) {
    lines.insert(lines.end(), world_.incident_lines.begin(), world_.incident_lines.end());
  } else {
    world_.incident_lines.clear();
  }
  return lines;
}

// The lines in a red band along the top, over everything but the menu.
void Appliance::draw_banner(const std::vector<std::string>& lines) {
  if (lines.empty()) return;
  render::TextOverlay& overlay = *frame_.overlay;
  const render::FontMetrics& m = overlay.metrics(frame_.banner_font);
  const double pad = m.cap_height * 0.6, width = size_.width - 2 * pad;
  std::vector<std::string> wrapped;
  for (const auto& line : lines)
    for (auto& w : overlay.wrap(frame_.banner_font, line, width - 2 * pad)) wrapped.push_back(std::move(w));
  overlay.fill({pad, pad, width, 2 * pad + static_cast<double>(wrapped.size()) * m.line_height}, {0.55f, 0.0f, 0.0f, 0.92f});
  for (std::size_t i = 0; i < wrapped.size(); ++i)
    overlay.text(frame_.banner_font, 2 * pad, pad * 1.5 + m.ascent + static_cast<double>(i) * m.line_height, wrapped[i],
                 {1, 1, 1, 1});
}

void Appliance::take_snapshots(TimeNs now) {
  for (const SnapshotSpec& spec : snapshots_->due(now)) {
    const auto rgba = frame_.compositor->read_rgba();
    cv::Mat image(size_.height, size_.width, CV_8UC4, const_cast<std::uint8_t*>(rgba.data())), bgra;
    cv::cvtColor(image, bgra, cv::COLOR_RGBA2BGRA);
    const std::string path = (std::filesystem::path(request_.snapshot_dir) / (spec.name + ".png")).string();
    if (!cv::imwrite(path, bgra)) {
      log()->error("snapshot {}: cannot write {}", spec.name, path);
      continue;
    }
    snapshots_taken_[spec.name] = path;
    // The camera frame's capture time (CLOCK_MONOTONIC): a test replays the scene to it.
    nlohmann::json& taken = snapshot_frames_[spec.name];
    taken = {{"frame", frames_},
             {"capture_ns", dev_.latest ? dev_.latest->t_ns : TimeNs{0}},
             {"camera_pose", world_.camera_tracked ? "tracked" : "scene"},
             {"camera_pose_predicted_ms", 1e-6 * static_cast<double>(world_.camera_ahead_ns)}};
    // Where the appliance put each tracked real object in this frame.
    for (std::size_t i = 0; i < world_.registered.real.size(); ++i)
      if (world_.registered.real[i].T_rcv_object)
        taken["tracked_objects"][world_.registered.real[i].name] = {
            {"pose_in_world", transform_json(world_.T_world_real[i])},
            {"pose", world_.objects_tracked ? "tracked" : "registered"}};
    log()->info("snapshot {}: {} (frame {})", spec.name, path, frames_);
    emit_event("snapshot", {{"name", spec.name}, {"path", path}, {"frame", frames_}});
  }
}

}  // namespace arkiosk::runtime
