#pragma once
// Ground truth for the compositor tests, computed on the CPU: boxes at known poses
// ray-cast through every pixel centre with Eq. 1, masks compared away from edges, and a
// fixture with a GLES 3 context (Mesa llvmpipe, EGL surfaceless).
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"

namespace arkiosk::render::test {

inline Intrinsics camera(ImageSize size) {
  Intrinsics k;
  k.fx = 0.81 * size.width;
  k.fy = 0.80 * size.width;
  k.cx = 0.497 * size.width;
  k.cy = 0.508 * size.height;
  return k;
}

inline constexpr ClipRange kClip{0.1, 10.0};

struct Box {
  Vec3 size;
  Transform T_camera_box;
};

// The camera Z where the ray through pixel (u, v) first meets the box, if it does.
inline std::optional<double> hit(const Box& box, const Intrinsics& k, double u, double v) {
  const Vec3 d_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // z = 1: t is camera Z
  const Transform inv = box.T_camera_box.inverse();
  const Vec3 o = inv.translation();
  const Vec3 d = inv.linear() * d_cam;
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double h = 0.5 * box.size[a];
    if (std::abs(d[a]) < 1e-15) {
      if (std::abs(o[a]) > h) return std::nullopt;
      continue;
    }
    double ta = (-h - o[a]) / d[a], tb = (h - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::nullopt;
  }
  return t0;
}

class Render : public ::testing::Test {
 protected:
  void SetUp() override {
    auto gl = HeadlessGl::create();
    ASSERT_TRUE(gl) << gl.error().message;
    gl_ = std::move(*gl);
  }
  std::unique_ptr<Compositor> compositor(ImageSize size) {
    auto c = Compositor::create(camera(size), size, kClip);
    EXPECT_TRUE(c) << c.error().message;
    return c ? std::move(*c) : nullptr;
  }
  std::unique_ptr<HeadlessGl> gl_;
};

// The real box in front, the virtual box behind it and to the side: partly hidden.
inline const Box kReal{{0.4, 0.4, 0.4}, make_transform(rotation_from_rotvec(Vec3(0.1, 0.35, 0.0)), Vec3(-0.08, 0.0, 2.0))};
inline const Box kVirtual{{0.35, 0.3, 0.3}, make_transform(rotation_from_rotvec(Vec3(0.5, 0.0, 0.2)), Vec3(0.3, 0.06, 2.35))};

// Which pixels show the virtual box `target` with the real boxes in front of it.
inline std::vector<bool> truth_mask(const Intrinsics& k, ImageSize size, const std::vector<Box>& real,
                                    const Box& target = kVirtual) {
  std::vector<bool> visible(static_cast<std::size_t>(size.width * size.height));
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      const auto z_virtual = hit(target, k, u, v);
      bool shown = z_virtual.has_value();
      for (const Box& b : real) {
        const auto z_real = hit(b, k, u, v);
        if (shown && z_real && *z_real < *z_virtual) shown = false;
      }
      visible[static_cast<std::size_t>(v * size.width + u)] = shown;
    }
  return visible;
}

inline std::vector<bool> rendered_mask(const std::vector<std::uint8_t>& rgba) {
  std::vector<bool> m(rgba.size() / 4);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = rgba[4 * i] > 127;
  return m;
}

struct Agreement {
  std::size_t compared = 0, agree = 0, visible = 0;
  double fraction() const { return compared ? static_cast<double>(agree) / static_cast<double>(compared) : 0; }
};

// Compares only pixels more than 1 px from an edge of the truth mask.
inline Agreement compare(const std::vector<bool>& truth, const std::vector<bool>& got, ImageSize size) {
  Agreement a;
  for (int v = 1; v + 1 < size.height; ++v)
    for (int u = 1; u + 1 < size.width; ++u) {
      const bool t = truth[static_cast<std::size_t>(v * size.width + u)];
      bool near_edge = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          near_edge |= truth[static_cast<std::size_t>((v + dv) * size.width + u + du)] != t;
      if (near_edge) continue;
      ++a.compared;
      a.visible += t;
      a.agree += got[static_cast<std::size_t>(v * size.width + u)] == t;
    }
  return a;
}

// The depth map is the real box's camera Z, ray-cast on the CPU: 0 (no data) off the box.
inline DepthMap ray_cast_depth(const Intrinsics& k, ImageSize size, const Box& box) {
  DepthMap d{size, std::vector<float>(static_cast<std::size_t>(size.width * size.height), 0.0f)};
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u)
      if (const auto z = hit(box, k, u, v)) d.z_m[static_cast<std::size_t>(v * size.width + u)] = static_cast<float>(*z);
  return d;
}

}  // namespace arkiosk::render::test
