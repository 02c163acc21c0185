#include "arkiosk/physics/gravity.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

namespace arkiosk::physics {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

Status positive(double value, const char* name, const char* hint) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    return fail(Errc::invalid_argument,
                std::string("gravity option ") + name + " = " + std::to_string(value) + " must be positive and finite (" +
                    hint + ")");
  }
  return {};
}

// |image motion| of a camera-frame point p moving with velocity v (pinhole, first order).
double image_rate(const Intrinsics& k, const Vec3& p, const Vec3& v) {
  const double iz = 1.0 / p.z();
  const double du = k.fx * (v.x() - p.x() * v.z() * iz) * iz;
  const double dv = k.fy * (v.y() - p.y() * v.z() * iz) * iz;
  return std::hypot(du, dv);
}

}  // namespace

Status check_options(const GravityOptions& o) {
  if (!o.gravity_screen.allFinite() || !(o.gravity_screen.norm() > 0.0) || !std::isfinite(o.gravity_screen.norm())) {
    return fail(Errc::invalid_argument,
                "gravity: the screen-space gravity vector must be finite and non-zero; (0, 1, 0) is straight down "
                "the screen");
  }
  if (!o.R_camera_screen.allFinite() || !is_rotation(o.R_camera_screen, 1e-6)) {
    return fail(Errc::invalid_argument,
                "gravity: R_camera_screen must be a rotation (orthonormal, det +1); the identity when the display "
                "shows the camera's image upright");
  }
  if (auto s = positive(o.step_px, "step_px", "pixels a corner may move per step; 1 is the paper's"); !s) return s;
  if (auto s = positive(o.max_translation_step_m, "max_translation_step_m", "metres, e.g. 0.005"); !s) return s;
  if (auto s = positive(o.max_rotation_step_rad, "max_rotation_step_rad", "radians, e.g. 0.02"); !s) return s;
  if (auto s = positive(o.contact_resolution_px, "contact_resolution_px", "pixels, e.g. 1/32"); !s) return s;
  if (auto s = positive(o.contact_resolution_m, "contact_resolution_m", "metres, e.g. 1e-4"); !s) return s;
  if (!(o.contact_probe_px >= 0.0) || !std::isfinite(o.contact_probe_px)) {
    return fail(Errc::invalid_argument, "gravity option contact_probe_px = " + std::to_string(o.contact_probe_px) +
                                            " must be finite and >= 0 (0.5 px is usual)");
  }
  if (!(o.min_contact_separation > 0.0 && o.min_contact_separation < 1.0)) {
    return fail(Errc::invalid_argument, "gravity option min_contact_separation = " +
                                            std::to_string(o.min_contact_separation) +
                                            " must be in (0, 1): a share of the object's diagonal, e.g. 0.1");
  }
  if (o.max_steps <= 0) {
    return fail(Errc::invalid_argument,
                "gravity option max_steps = " + std::to_string(o.max_steps) + " must be positive, e.g. 20000");
  }
  return {};
}

Vec3 gravity_in_camera(const GravityOptions& o) { return (o.R_camera_screen * o.gravity_screen).normalized(); }

Vec3 gravity_in_object(const Vec3& g_camera, const Transform& T_camera_object) {
  return T_camera_object.linear().transpose() * g_camera;
}

const char* to_string(SettleStop stop) {
  switch (stop) {
    case SettleStop::running: return "running";
    case SettleStop::resting: return "resting";
    case SettleStop::step_limit: return "step_limit";
    case SettleStop::out_of_view: return "out_of_view";
    case SettleStop::no_support: return "no_support";
    case SettleStop::stuck: return "stuck";
    case SettleStop::starts_in_collision: return "starts_in_collision";
  }
  return "?";
}

const char* describe(SettleStop stop) {
  switch (stop) {
    case SettleStop::running: return "still settling";
    case SettleStop::resting: return "resting on three contacts";
    case SettleStop::step_limit: return "stopped at the step limit before it came to rest";
    case SettleStop::out_of_view: return "fell out of the camera's view: the world cannot see any of it";
    case SettleStop::no_support:
      return "no support: it lies beyond the lowest real surface along gravity, nothing can stop it";
    case SettleStop::stuck: return "stuck: blocked only by its own contacts, it can turn no further";
    case SettleStop::starts_in_collision: return "the starting pose already collides with the real world";
  }
  return "?";
}

const char* to_string(SettlePhase phase) {
  switch (phase) {
    case SettlePhase::fall: return "fall";
    case SettlePhase::pivot: return "pivot";
    case SettlePhase::hinge: return "hinge";
    case SettlePhase::done: return "done";
  }
  return "?";
}

Result<Settler> Settler::create(CollisionWorld& world, const Body& body, const Transform& T_camera_object,
                                const Intrinsics& intrinsics, const GravityOptions& options) {
  if (auto ok = check_options(options); !ok) return tl::unexpected(ok.error());
  if (!(intrinsics.fx > 0.0) || !(intrinsics.fy > 0.0) || !std::isfinite(intrinsics.fx) ||
      !std::isfinite(intrinsics.fy) || !std::isfinite(intrinsics.cx) || !std::isfinite(intrinsics.cy)) {
    return fail(Errc::invalid_argument,
                "gravity: the intrinsics need positive, finite focal lengths and a finite principal point");
  }
  if (!body.bounds.min.allFinite() || !body.bounds.max.allFinite() || !body.centroid_object.allFinite() ||
      !(body.bounds.diagonal() > 0.0f)) {
    return fail(Errc::invalid_argument, "gravity: the body needs finite bounds with a positive diagonal and a finite "
                                        "centroid (object frame, metres)");
  }
  if (!T_camera_object.matrix().allFinite() || !is_rotation(T_camera_object.linear(), 1e-6)) {
    return fail(Errc::invalid_argument, "gravity: T_camera_object must be finite with a rotation (det +1)");
  }
  Settler s(world, body, T_camera_object, intrinsics, options);
  s.start();
  return s;
}

Settler::Settler(CollisionWorld& world, const Body& body, const Transform& T, const Intrinsics& k,
                 const GravityOptions& o)
    : world_(&world), body_(body), k_(k), o_(o), g_(gravity_in_camera(o)),
      separation_m_(o.min_contact_separation * body.bounds.diagonal()), support_(world.support_limit(g_)) {
  result_.T_camera_object = T;
  result_.gravity_camera = g_;
  result_.gravity_object = gravity_in_object(g_, T);
}

ContactReport Settler::ask(const Transform& T) {
  ++result_.queries;
  ContactQuery q;
  q.held = std::span<const Vec3>(held_.data(), static_cast<std::size_t>(held_count_));
  q.clearance_m = held_count_ > 0 ? separation_m_ : 0.0;
  return world_->query(T, q);
}

void Settler::stop(SettleStop why) {
  result_.stop = why;
  phase_ = SettlePhase::done;
  result_.contact_count = held_count_;
  for (int i = 0; i < 3; ++i) {
    result_.contacts_object[i] = i < held_count_ ? held_[i] : Vec3::Zero();
    result_.contacts_camera[i] = i < held_count_ ? Vec3(result_.T_camera_object * held_[i]) : Vec3::Zero();
  }
  result_.gravity_object = gravity_in_object(g_, result_.T_camera_object);
}

void Settler::start() {
  const ContactReport r = ask(result_.T_camera_object);
  if (r.collides) return stop(SettleStop::starts_in_collision);
  if (r.out_of_view) return stop(SettleStop::out_of_view);
  double lowest = kInfinity;
  for (int i = 0; i < 8; ++i)
    lowest = std::min(lowest, g_.dot(result_.T_camera_object * body_.bounds.corner(i).cast<double>()));
  if (lowest > support_) return stop(SettleStop::no_support);
}

Transform Settler::motion(double param) const {
  const Transform& T = result_.T_camera_object;
  if (phase_ == SettlePhase::fall) {
    Transform out = T;
    out.translation() += param * g_;
    return out;
  }
  Transform A = Transform::Identity();
  A.linear() = Eigen::AngleAxisd(param, axis_).toRotationMatrix();
  A.translation() = axis_point_ - A.linear() * axis_point_;
  return A * T;
}

void Settler::rates(double& px_per_unit, double& m_per_unit) const {
  px_per_unit = 0.0;
  m_per_unit = phase_ == SettlePhase::fall ? 1.0 : 0.0;
  for (int i = 0; i < 8; ++i) {
    const Vec3 q = result_.T_camera_object * body_.bounds.corner(i).cast<double>();
    const Vec3 v = phase_ == SettlePhase::fall ? g_ : Vec3(axis_.cross(q - axis_point_));
    if (phase_ != SettlePhase::fall) m_per_unit = std::max(m_per_unit, v.norm());
    if (q.z() > 1e-9) px_per_unit = std::max(px_per_unit, image_rate(k_, q, v));
  }
}

void Settler::choose_phase() {
  const Transform& T = result_.T_camera_object;
  const Vec3 c = T * body_.centroid_object;
  for (;;) {
    if (held_count_ == 0) {
      phase_ = SettlePhase::fall;
      return;
    }
    if (held_count_ == 1) {
      const Vec3 p = T * held_[0];
      const Vec3 r = c - p;
      if (r.dot(g_) > 0.0) {  // hanging below its only contact: it slips off and falls
        held_count_ = 0;
        ++result_.releases;
        continue;
      }
      Vec3 a = r.cross(g_);
      if (a.norm() <= 1e-9 * std::max(r.norm(), 1e-9)) {
        // Centroid straight over the contact: no torque. Tip it about an axis across g.
        a = g_.cross(std::abs(g_.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY());
      }
      phase_ = SettlePhase::pivot;
      axis_point_ = p;
      axis_ = a.normalized();
      return;
    }
    if (held_count_ == 2) {
      const Vec3 p1 = T * held_[0], p2 = T * held_[1];
      Vec3 e = (p2 - p1).normalized();
      const Vec3 r = c - p1;
      const Vec3 r_perp = r - e * e.dot(r);
      if (r_perp.dot(g_) > 0.0) {  // hanging below the hinge: let go of the second contact
        held_count_ = 1;
        ++result_.releases;
        continue;
      }
      // Centroid straight over the hinge (turn ~ 0): either side will do, as it would
      // for any disturbance.
      const double turn = e.cross(r_perp).dot(g_);
      if (turn < 0.0) e = -e;
      phase_ = SettlePhase::hinge;
      axis_point_ = p1;
      axis_ = e;
      return;
    }
    // Three contacts: at rest when the centroid lies over the triangle along g.
    const Vec3 p[3] = {T * held_[0], T * held_[1], T * held_[2]};
    int outside_edge = -1;
    for (int i = 0; i < 3; ++i) {
      const Vec3& a = p[i];
      const Vec3& b = p[(i + 1) % 3];
      const Vec3& o = p[(i + 2) % 3];
      const double side_c = (b - a).cross(c - a).dot(g_);
      const double side_o = (b - a).cross(o - a).dot(g_);
      if (side_c * side_o < 0.0) outside_edge = i;
    }
    if (outside_edge < 0) {
      result_.stable = true;
      return stop(SettleStop::resting);
    }
    // It hangs over one edge: turn on about it.
    const Vec3 a = held_[outside_edge], b = held_[(outside_edge + 1) % 3];
    held_[0] = a;
    held_[1] = b;
    held_count_ = 2;
    ++result_.releases;
  }
}

void Settler::take_contacts(const Transform& T_probe) {
  while (held_count_ < 3) {
    const ContactReport r = ask(T_probe);
    if (!r.collides || !r.has_farthest) return;
    if (held_count_ > 0 && r.farthest_m < separation_m_) return;
    const Vec3 contact = held_count_ == 0 ? r.deepest_object : r.farthest_object;
    held_[static_cast<std::size_t>(held_count_)] = contact;
    ++held_count_;
  }
}

bool Settler::step() {
  if (done()) return false;
  const auto t0 = std::chrono::steady_clock::now();
  struct Clock {
    std::chrono::steady_clock::time_point t0;
    double& total;
    ~Clock() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  } clock{t0, result_.seconds};

  if (result_.steps >= o_.max_steps) {
    stop(SettleStop::step_limit);
    return false;
  }
  double px_rate, m_rate;
  rates(px_rate, m_rate);
  const double limit = phase_ == SettlePhase::fall ? o_.max_translation_step_m : o_.max_rotation_step_rad;
  const double full = px_rate > 0.0 ? std::min(limit, o_.step_px / px_rate) : limit;
  const Transform next = motion(full);
  const ContactReport r = ask(next);
  ++result_.steps;
  if (!r.collides) {
    result_.T_camera_object = next;
    if (r.out_of_view) {
      stop(SettleStop::out_of_view);
      return false;
    }
    if (phase_ == SettlePhase::fall) {
      double lowest = kInfinity;
      for (int i = 0; i < 8; ++i) lowest = std::min(lowest, g_.dot(next * body_.bounds.corner(i).cast<double>()));
      if (lowest > support_) {
        stop(SettleStop::no_support);
        return false;
      }
    } else {
      choose_phase();  // lets go of a contact the centroid has passed below
    }
    return !done();
  }
  // Bisect the step to the contact.
  double lo = 0.0, hi = full;
  for (int i = 0; i < 60; ++i) {
    if ((hi - lo) * px_rate <= o_.contact_resolution_px && (hi - lo) * m_rate <= o_.contact_resolution_m) break;
    const double mid = 0.5 * (lo + hi);
    if (ask(motion(mid)).collides) hi = mid;
    else lo = mid;
  }
  const double probe = std::max(hi, px_rate > 0.0 ? lo + o_.contact_probe_px / px_rate : hi);
  const Transform T_probe = motion(probe), T_hit = motion(hi);
  const int before = held_count_;
  take_contacts(T_probe);
  if (held_count_ == before) take_contacts(T_hit);
  result_.T_camera_object = motion(lo);
  if (held_count_ == before) {
    // Blocked, but by nothing it can hold (every blocker is in a held patch): it cannot
    // move on in this phase.
    stop(SettleStop::stuck);
    return false;
  }
  choose_phase();
  return !done();
}

Result<SettleResult> settle(CollisionWorld& world, const Body& body, const Transform& T_camera_object,
                            const Intrinsics& intrinsics, const GravityOptions& options) {
  auto s = Settler::create(world, body, T_camera_object, intrinsics, options);
  if (!s) return tl::unexpected(s.error());
  while (s->step()) {
  }
  return s->result();
}

}  // namespace arkiosk::physics
