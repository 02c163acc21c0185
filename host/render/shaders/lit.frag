#version 300 es
// Virtual objects: a head light (the light sits at the camera), or flat colour when
// u_unlit is set (tests read the colour as a coverage mask). Output is premultiplied.
//
// Soft occlusion edges (ARKIOSK_SOFT): instead of the hard depth test against the real
// world, each fragment compares its Z with the real world's Z (u_real_z) at its own pixel
// (half the weight) and at four neighbours u_radius_px away (an eighth each), and blends:
// visibility = clamp(0.5 + (real - virtual) / ramp), the ramp a fraction of the distance.
// At real == virtual it is half visible, so the edge sits where the hard test puts it;
// no-data pixels never occlude. The compositor links it
// twice, with ARKIOSK_SOFT 0 and 1 defined after the version line: llvmpipe would run
// the taps under a mask for every fragment otherwise.
#ifndef ARKIOSK_SOFT
#define ARKIOSK_SOFT 1
#endif
// ARKIOSK_TEXTURED: procedural materials from the object-space position (render/mesh.hpp
// Material), linked only for frames that have a non-plain object.
#ifndef ARKIOSK_TEXTURED
#define ARKIOSK_TEXTURED 1
#endif
precision highp float;
uniform vec3 u_colour;
uniform bool u_unlit;
uniform highp sampler2D u_real_z;  // camera Z in metres; 0 or NaN: no data
uniform bool u_real_z_bottom_up;   // a render target (GL rows) rather than an uploaded map (row 0 at the top)
uniform vec2 u_viewport;
uniform float u_real_scale;        // 1 + depth bias per metre
uniform float u_ramp_fraction;
uniform float u_min_ramp_m;
uniform float u_radius_px;
uniform int u_material;            // 0 plain, 1 wood, 2 tiles, 3 plaster, 4 fabric
in vec3 v_normal;
in float v_z;
in vec3 v_object;
out vec4 o_colour;

#if ARKIOSK_TEXTURED
float hash(vec3 p) { return fract(sin(dot(p, vec3(12.9898, 78.233, 37.719))) * 43758.5453); }

// A brightness factor around 1 for the material at object-space point p (metres).
float material_shade(vec3 p) {
  if (u_material == 1) {  // wood: wavy rings along x
    float rings = sin(60.0 * (p.x + 0.02 * sin(9.0 * p.y) + 0.015 * sin(17.0 * p.z)));
    return 0.8 + 0.2 * (0.5 + 0.5 * rings);
  }
  if (u_material == 2) {  // tiles: 30 cm squares in two tones with grout lines
    vec2 q = p.xy / 0.3;
    vec2 f = fract(q);
    float grout = step(0.04, f.x) * step(0.04, f.y);
    float tone = mod(floor(q.x) + floor(q.y), 2.0);
    return mix(0.45, 0.85 + 0.15 * tone, grout);
  }
  if (u_material == 3) return 0.9 + 0.1 * hash(floor(p * 80.0));  // plaster: fine grain
  if (u_material == 4) {                                           // fabric: a weave
    return 0.85 + 0.15 * sin(400.0 * p.x) * sin(400.0 * (p.y + p.z));
  }
  return 1.0;
}
#endif

#if ARKIOSK_SOFT
float visibility(vec2 window) {
  ivec2 size = textureSize(u_real_z, 0);
  vec2 uv = window / u_viewport;
  if (!u_real_z_bottom_up) uv.y = 1.0 - uv.y;
  ivec2 pixel = clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1);
  float real = texelFetch(u_real_z, pixel, 0).r;
  // No data: zero, negative, or NaN/infinity (tested on the bits: ES compilers may
  // assume NaN away).
  if (!(real > 0.0) || (floatBitsToUint(real) & 0x7f800000u) == 0x7f800000u) return 1.0;
  float ramp = max(u_ramp_fraction * v_z, u_min_ramp_m);
  return clamp(0.5 + (real * u_real_scale - v_z) / ramp, 0.0, 1.0);
}
#endif

void main() {
  float lambert = abs(normalize(v_normal).z);  // add_mesh never passes a zero normal
  vec3 c = u_unlit ? u_colour : u_colour * (0.25 + 0.75 * lambert);
#if ARKIOSK_TEXTURED
  if (!u_unlit) c *= material_shade(v_object);
#endif
  float a = 1.0;
#if ARKIOSK_SOFT
  {
    vec2 p = gl_FragCoord.xy;
    float r = u_radius_px;
    a = 0.5 * visibility(p) + 0.125 * (visibility(p + vec2(r, 0.0)) + visibility(p - vec2(r, 0.0)) +
                                       visibility(p + vec2(0.0, r)) + visibility(p - vec2(0.0, r)));
    if (a <= 0.0) discard;  // wholly hidden: leave the depth buffer to what is behind
  }
#endif
  o_colour = vec4(c * a, a);
}
