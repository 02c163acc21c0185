#version 300 es
// Shadows of the virtual objects on the real surfaces: each pixel's real surface (camera
// Z from the depth buffer of the registered models, or from a camera-Z texture: the depth
// map or the soft edges' real Z) is carried into the light's frame and compared with the
// shadow map over a disc of taps (percentage-closer filtering: soft edges as wide as
// u_penumbra_m). Pixels without a real surface receive nothing, nor do those a real
// model already shades from the light. Output a: the
// compositor blends it so that it darkens the camera image by a, and in the alpha key
// becomes a black shadow of alpha a over nothing. Drawn at half size into the shadows'
// mask: fragment (i, j) is window pixel (2i, 2j); shadow_apply.frag blends it, as a.
//
// Linked once per receiver (the compositor's shadow_receive[]), so no fragment pays for
// a branch it does not take (a software rasteriser runs both sides of one):
// ARKIOSK_FROM_DEPTH_BUFFER reads the models' window depth, else u_real_z's camera Z;
// ARKIOSK_REAL_MODELS: there are real models (their real_z is bottom-up, the depth
// map top-down), and their map is tested too.
#ifndef ARKIOSK_FROM_DEPTH_BUFFER
#define ARKIOSK_FROM_DEPTH_BUFFER 1
#endif
#ifndef ARKIOSK_REAL_MODELS
#define ARKIOSK_REAL_MODELS 1
#endif
precision highp float;
uniform highp sampler2D u_depth_buffer;  // window depth (model-based, hard edges)
uniform highp sampler2D u_real_z;        // camera Z in metres, 0 or NaN: none
uniform vec2 u_clip;                     // near, far
uniform vec2 u_viewport;
uniform vec4 u_intrinsics;               // fx, fy, cx, cy (Eq. 1, pixel centres on integers)
uniform mat4 u_light_from_camera;
uniform vec4 u_light_box;                // x0, y0, 1 / width, 1 / height: the map's extent
uniform vec2 u_light_depth;              // z0, 1 / (z1 - z0): the map's depth, linear in z
uniform highp sampler2DShadow u_shadow_map;
uniform highp sampler2DShadow u_real_map;  // the real models from z0 on, over 1 / u_real_reach
uniform float u_real_reach;
uniform float u_penumbra_m;
uniform float u_bias_m;
uniform float u_opacity;
out vec4 o_colour;

// The window pixel this mask texel stands for (its centre, in window coordinates).
vec2 window() { return min(floor(gl_FragCoord.xy) * 2.0, u_viewport - 1.0) + 0.5; }

float camera_z() {
#if ARKIOSK_FROM_DEPTH_BUFFER
  float d = texelFetch(u_depth_buffer, ivec2(window()), 0).r;
  if (d >= 1.0) return 0.0;
  float n = u_clip.x, f = u_clip.y;
  return n * f / (f - d * (f - n));
#else
  ivec2 size = textureSize(u_real_z, 0);
  vec2 uv = window() / u_viewport;
#if !ARKIOSK_REAL_MODELS
  uv.y = 1.0 - uv.y;
#endif
  float z = texelFetch(u_real_z, clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1), 0).r;
  if (!(z > 0.0) || (floatBitsToUint(z) & 0x7f800000u) == 0x7f800000u) return 0.0;
  return z;
#endif
}

void main() {
  float z = camera_z();
  if (z <= 0.0) discard;
  vec2 w = window();
  vec2 pixel = vec2(w.x - 0.5, u_viewport.y - w.y - 0.5);
  vec3 p = vec3((pixel - u_intrinsics.zw) / u_intrinsics.xy * z, z);
  vec3 l = (u_light_from_camera * vec4(p, 1.0)).xyz;
  // Beyond the shadows' reach the real models' map knows nothing: nothing is shaded there.
  if (l.z > u_light_depth.x + 1.0 / u_real_reach) discard;
  vec2 uv = (l.xy - u_light_box.xy) * u_light_box.zw;
  vec2 radius = 0.5 * u_penumbra_m * u_light_box.zw;
  // Outside the map (the objects' extent, grown by the penumbra): nothing can shade it.
  if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) discard;
  // Behind every occluder along the light still compares as behind: clamped to the far end.
  float ref = min((l.z - u_bias_m - u_light_depth.x) * u_light_depth.y, 1.0);
  // Four taps on a disc (a rotated grid); each is a bilinear test, lit where ref <= the
  // occluder's depth, so together they ramp smoothly across the penumbra.
  const vec2 taps[4] = vec2[4](vec2(-0.25, -0.75), vec2(0.75, -0.25), vec2(0.25, 0.75), vec2(-0.75, 0.25));
  // A real model between the surface and the light already shades it in the camera's
  // image: no second shadow there. The surface is its own nearest real occluder, so
  // that test allows a centimetre (the map's texels are a few millimetres).
  float ref_real = min((l.z - 0.01 - u_light_depth.x) * u_real_reach, 1.0);
  float shadowed = 0.0;
  for (int i = 0; i < 4; ++i) {
    vec2 q = uv + taps[i] * radius;
#if ARKIOSK_REAL_MODELS
    shadowed += (1.0 - texture(u_shadow_map, vec3(q, ref))) * texture(u_real_map, vec3(q, ref_real));
#else
    shadowed += 1.0 - texture(u_shadow_map, vec3(q, ref));
#endif
  }
  float a = u_opacity * shadowed / 4.0;
  if (a <= 0.0) discard;
  o_colour = vec4(a);
}
