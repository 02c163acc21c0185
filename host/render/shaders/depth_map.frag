#version 300 es
// Depth-based occlusion: a camera-space depth map (metres, row 0 at the top) into the
// depth buffer with the virtual camera's projection. Pixels with no data (0, negative,
// NaN) are discarded and never occlude. The bias pushes the real surface back by a
// fraction of its distance, so a virtual object resting on it is not swallowed.
precision highp float;
uniform highp sampler2D u_depth;
uniform vec2 u_viewport;
uniform vec4 u_projection_zw;  // m22, m23, m32, m33 of the GL projection
uniform float u_bias_per_m;
out vec4 o_colour;
void main() {
  vec2 uv = vec2(gl_FragCoord.x / u_viewport.x, 1.0 - gl_FragCoord.y / u_viewport.y);
  float z = texture(u_depth, uv).r;
  // No data: zero, negative, or NaN/infinity (tested on the bits: ES compilers may
  // assume NaN away).
  if (!(z > 0.0) || (floatBitsToUint(z) & 0x7f800000u) == 0x7f800000u) discard;
  z *= 1.0 + u_bias_per_m;
  float clip_z = u_projection_zw.x * z + u_projection_zw.y;
  float clip_w = u_projection_zw.z * z + u_projection_zw.w;
  gl_FragDepth = clamp(0.5 * (clip_z / clip_w) + 0.5, 0.0, 1.0);
  o_colour = vec4(0.0);
}
