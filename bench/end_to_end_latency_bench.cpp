// End-to-end latency (issue 9): from an emulated tracker report to the frame that first
// shows the object pose it caused, as that frame leaves the renderer. The whole path
// runs as in `arkiosk run`: the emulated tracker (the firmware core behind umockdev) ->
// the real hidapi -> the tracker's reader thread -> the real-time loop (manipulation,
// every sample collision-checked against the wall scene's depth map) -> the render loop
// (the wall scene at 1280x720 over a camera picture, model-based occlusion, on this
// machine's GL) -> glFinish.
// The pointer holds the lamp and sways it along the wall, so every report moves it.
//
// For each frame, as the appliance's frame builder draws it (runtime's frame_builder.cpp):
// the pose is sampled again just before the virtual pass (Frame::before_virtual, once the
// camera image and the real world are rendered) and predicted to when the frame will
// be finished (control::predict_object_pose, from the pointer's 1 kHz history, to the
// median of the last frames' sample-to-finish time, control::PresentationEstimate).
// latency = (frame finished) - (the time of the newest report the loop had published at
// the late sample, as the tracker's clock mapping gives it): the age of the pose on
// screen as the frame leaves, counted once per report shown; beside it, the age the pose
// sampled as the frame began would have had. Reports come every millisecond, so the
// newest is always fresh. Two render paces: back to back, and at 30 Hz as a camera paces
// the appliance. The prediction's error: the drawn pose against the trajectory's truth
// at the frame's finish (mm and degrees), beside the error of the unpredicted pose.
// Baselines in the same runs: the tracker path alone (report to pose history, the reader
// thread's own figure) and the frame's own render time.
//
// Run under umockdev's preload: umockdev-wrapper build/default/bench/end_to_end_latency_bench [runs]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "arkiosk/control/control.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/physics/collision_world.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"
#include "arkiosk/render/world_view.hpp"
#include "arkiosk/tracker/stream.hpp"

namespace {

using namespace arkiosk;
using namespace arkiosk::control;

double quantile(std::vector<double> v, double f) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(f * static_cast<double>(v.size() - 1))];
}
double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

[[noreturn]] void die(const std::string& why) {
  std::fprintf(stderr, "end_to_end_latency_bench: %s\n", why.c_str());
  std::exit(1);
}

// How far apart two poses are: millimetres and degrees.
std::pair<double, double> pose_error(const Transform& a, const Transform& b) {
  const double mm = 1e3 * (a.translation() - b.translation()).norm();
  const double deg = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
  return {mm, deg};
}

// One run's figures, per frame that showed a new pose.
struct RunFigures {
  std::vector<double> latency_ms, early_latency_ms, render_ms, predicted_mm, predicted_deg, held_mm, held_deg;
  std::size_t blocked = 0;  // frames whose pose the wall or the floor stopped (none expected)
};

const Vec3 kTip(0.0, 0.0, 0.12);  // the pointer's tip in its receiver

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const double seconds = 3.0;
  auto loaded = render::load_named_scene(ARKIOSK_BENCH_SCENES "/wall.json");
  if (!loaded) die(loaded.error().message);
  const render::Scene scene = std::move(*loaded);
  auto lamp_found = find_virtual(scene, "lamp");
  if (!lamp_found) die(lamp_found.error().message);
  const render::SceneObject& lamp = **lamp_found;
  auto depth = scene_depth_map(scene, std::nullopt);  // on its own context, before ours
  if (!depth) die(depth.error().message);
  auto collider = physics::DepthCollider::create(scene.intrinsics, *depth);
  if (!collider) die(collider.error().message);
  auto points = point_set_of(lamp.mesh, physics::PointSet::Kind::bounding_box);
  if (!points) die(points.error().message);
  auto bounds = physics::bounds_of(vertices_of(lamp.mesh));
  if (!bounds) die(bounds.error().message);

  ManipulationSetup setup;
  setup.tip_in_receiver = kTip;
  setup.T_world_tracker = scene.rig ? scene.rig->T_world_tracker : Transform::Identity();
  setup.T_world_camera = scene.T_world_camera;
  const Transform T_world_lamp = lamp.T_world_object;
  const Vec3 grab = T_world_lamp * Vec3(0, 0, 0.8);
  // Held from the start, lifted 5 cm off the floor within the first half second, then
  // swayed 10 cm along the wall (x) and turned 10 degrees either way about the vertical
  // through the tip, at 0.5 Hz: never blocked.
  const auto pointer_in_world = [setup, grab](double t) {
    const double phase = 2 * M_PI * 0.5 * t;
    const Mat3 R = Eigen::AngleAxisd(10.0 * M_PI / 180.0 * std::sin(phase), Vec3::UnitZ()).toRotationMatrix();
    const Vec3 tip = grab + Vec3(0.1 * std::sin(phase), 0, 0.05 * (1.0 - std::exp(-t / 0.1)));
    return make_transform(R, tip - R * setup.tip_in_receiver);
  };
  const auto motion = [setup, pointer_in_world](double t) {
    hil::ReceiverPoses p;
    p.camera = p.object = Transform::Identity();
    p.pointer = setup.T_world_tracker.inverse() * pointer_in_world(t);
    p.pointer_button = true;
    return p;
  };

  auto gl = render::HeadlessGl::create();
  if (!gl) die(gl.error().message);
  auto compositor = render::Compositor::create(scene.intrinsics, scene.size, scene.clip);
  if (!compositor) die(compositor.error().message);
  render::Compositor& c = **compositor;
  const Transform T_camera_world = scene.T_world_camera.inverse();
  render::Frame frame;
  for (const auto& o : scene.real)
    frame.real.push_back({c.add_mesh(o.mesh), T_camera_world * o.T_world_object, o.colour, false, o.material});
  // The camera's picture as the background, uploaded every frame as a camera frame is:
  // the emulated camera's view of the real world.
  auto world_view = render::WorldRenderer::create(scene);
  if (!world_view) die(world_view.error().message);
  auto view = (*world_view)->render(scene.T_world_camera);
  if (!view) die(view.error().message);
  const render::RgbImage background = std::move(view->colour);
  frame.video = render::view_of(background);
  const std::size_t lamp_mesh = c.add_mesh(lamp.mesh);
  frame.virtual_objects.push_back({lamp_mesh, T_camera_world * T_world_lamp, lamp.colour, false, lamp.material});
  std::printf("end-to-end latency on %s, the wall scene at %dx%d, %d run(s) of %.0f s per pace\n",
              (*gl)->renderer().c_str(), scene.size.width, scene.size.height, runs, seconds);

  for (const double pace_hz : {0.0, 30.0}) {
    std::vector<double> p50s, p99s, early99s, renders, hist50, hist99, pred_mm, pred_deg, held_mm, held_deg;
    for (int run = 0; run < runs; ++run) {
      hil::EmulatorOptions options;
      options.queue_reports = 1000;
      auto emulator = hil::TrackerEmulator::start(hil::motion_from(motion), options);
      if (!emulator) die(emulator.error().message);
      const std::int64_t origin = (*emulator)->clock_origin_ns();
      auto m = Manipulator::create(*collider, *points, setup, T_world_lamp);
      if (!m) die(m.error().message);
      auto world = physics::DepthWorld::create(*collider, *points, setup.collision);
      if (!world) die(world.error().message);
      LoopOptions loop_options;
      loop_options.settle_on_release = false;
      auto loop = RealtimeLoop::start(*m, nullptr, {*bounds, centroid_of(lamp.mesh)}, loop_options);
      if (!loop) die(loop.error().message);
      RealtimeLoop& rt = **loop;
      std::mutex mutex;
      std::vector<double> history_ms;
      std::atomic<bool> counting{false};
      // The true time of each report, by the loop's sample time (the host time the
      // clock mapping gave it): the frame's pose carries that sample time.
      tracker::TrackerStream stream({}, [&](const tracker::PoseReport& r, TimeNs t, TimeNs read) {
        rt.offer(pointer_sample_of(r, t));
        if (counting) {
          const std::lock_guard lock(mutex);
          history_ms.push_back(1e-6 * static_cast<double>(read - (origin + r.device_time_us * 1000LL)));
        }
      });
      while (stream.stats().reports < 600) std::this_thread::sleep_for(std::chrono::milliseconds(5));  // lifted
      counting = true;
      // The truth: the lamp carried rigidly by the pointer as the trajectory has it, from
      // where the loop held it at its first sample (the grab's offset).
      std::optional<Transform> grabbed;
      const auto pointer_at = [&](TimeNs host_ns) {
        return pointer_in_world(1e-9 * static_cast<double>(host_ns - origin));
      };
      const tracker::PoseHistory& pointer = stream.history(tracker::Receiver::pointer);
      PresentationEstimate from_late;
      RunFigures fig;
      ObjectPose early, late;
      Transform drawn = T_world_lamp;
      TimeNs late_ns = 0;
      frame.before_virtual = [&](std::vector<render::Instance>& v) {
        late_ns = monotonic_ns();
        rt.latest(late);
        drawn = predict_object_pose(late, pointer, setup.T_world_tracker, from_late.at(late_ns));
        v[0].T_camera_object = T_camera_world * drawn;
      };
      std::uint64_t shown_samples = 0;
      const TimeNs start = monotonic_ns(), period = pace_hz > 0 ? TimeNs(1e9 / pace_hz) : 0;
      TimeNs next = start;
      while (monotonic_ns() - start < s_to_ns(seconds)) {
        if (period > 0) {
          next += period;
          std::this_thread::sleep_for(std::chrono::nanoseconds(std::max<TimeNs>(0, next - monotonic_ns())));
        }
        const TimeNs begin = monotonic_ns();
        rt.latest(early);
        frame.virtual_objects[0].T_camera_object = T_camera_world * early.T_world_object.transform();
        if (auto ok = c.render(frame); !ok) die(ok.error().message);
        c.finish();
        const TimeNs done = monotonic_ns();
        from_late.presented(late_ns, done);
        fig.render_ms.push_back(1e-6 * static_cast<double>(done - begin));
        // Only a pose no frame has shown yet: this frame is the first to show it.
        fig.blocked += late.blocked;
        if (late.held && !late.blocked && late.samples > shown_samples && late.sample_t_ns > 0) {
          fig.latency_ms.push_back(1e-6 * static_cast<double>(done - late.sample_t_ns));
          if (early.sample_t_ns > 0) fig.early_latency_ms.push_back(1e-6 * static_cast<double>(done - early.sample_t_ns));
          if (!grabbed) grabbed = pointer_at(late.sample_t_ns).inverse() * late.T_world_object.transform();
          const Transform truth = pointer_at(done) * *grabbed;
          const auto [pmm, pdeg] = pose_error(drawn, truth);
          const auto [hmm, hdeg] = pose_error(late.T_world_object.transform(), truth);
          fig.predicted_mm.push_back(pmm);
          fig.predicted_deg.push_back(pdeg);
          fig.held_mm.push_back(hmm);
          fig.held_deg.push_back(hdeg);
          shown_samples = late.samples;
        }
      }
      frame.before_virtual = nullptr;
      counting = false;
      stream.stop();
      rt.stop();
      const std::lock_guard lock(mutex);
      p50s.push_back(quantile(fig.latency_ms, 0.5));
      p99s.push_back(quantile(fig.latency_ms, 0.99));
      early99s.push_back(quantile(fig.early_latency_ms, 0.99));
      renders.push_back(median(fig.render_ms));
      hist50.push_back(quantile(history_ms, 0.5));
      hist99.push_back(quantile(history_ms, 0.99));
      pred_mm.push_back(quantile(fig.predicted_mm, 0.99));
      pred_deg.push_back(quantile(fig.predicted_deg, 0.99));
      held_mm.push_back(quantile(fig.held_mm, 0.99));
      held_deg.push_back(quantile(fig.held_deg, 0.99));
      std::printf("  %s run %d: %zu frames (%zu blocked), report to frame p50 %.2f ms, p99 %.2f ms (sampled at the frame's start: "
                  "p99 %.2f ms); render %.2f ms; report to history p50 %.3f ms, p99 %.3f ms; error at the frame's "
                  "finish p99 %.2f mm, %.3f deg predicted, %.2f mm, %.3f deg unpredicted\n",
                  pace_hz > 0 ? "30 Hz" : "free ", run + 1, fig.latency_ms.size(), fig.blocked, p50s.back(), p99s.back(),
                  early99s.back(), renders.back(), hist50.back(), hist99.back(), pred_mm.back(), pred_deg.back(),
                  held_mm.back(), held_deg.back());
    }
    const double e2e = median(p50s), render = median(renders), history = median(hist50);
    std::printf("%s: report to frame p50 %.2f ms, p99 %.2f ms (medians of %d runs; sampled at the frame's start "
                "p99 %.2f ms); baseline in the same runs: report to history p50 %.3f ms (x%.0f), p99 %.3f ms; "
                "render alone %.2f ms (x%.2f); prediction error at the frame's finish p99 %.2f mm, %.3f deg "
                "(unpredicted %.2f mm, %.3f deg)\n",
                pace_hz > 0 ? "paced at 30 Hz like a camera" : "frames back to back", e2e, median(p99s), runs,
                median(early99s), history, e2e / history, median(hist99), render, e2e / render, median(pred_mm),
                median(pred_deg), median(held_mm), median(held_deg));
  }
  return 0;
}
