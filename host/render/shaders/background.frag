#version 300 es
// The camera frame behind everything, in the camera's own layout: RGB, YUV 4:2:0 as
// NV12 (Y, then interleaved Cb Cr) or I420 (Y, Cb, Cr), or YUYV 4:2:2 (a webcam's: each
// RGBA texel one pixel pair, Y0 Cb Y1 Cr), converted here so the CPU never touches a
// pixel. Texture row 0 is the image's top row; 4:2:0 chroma is shared by 2x2 pixels.
// The compositor links one program per layout by defining ARKIOSK_FORMAT after the
// version line, so no pixel pays for a branch.
#ifndef ARKIOSK_FORMAT
#define ARKIOSK_FORMAT 0  // 0 RGB, 1 NV12, 2 I420, 3 YUYV (PixelFormat's order)
#endif
precision highp float;
precision highp int;
uniform highp sampler2D u_plane0;
uniform highp sampler2D u_plane1;
uniform highp sampler2D u_plane2;
uniform mat3 u_yuv_matrix;   // rgb = u_yuv_matrix * (yuv - u_yuv_offset), values 0..1
uniform vec3 u_yuv_offset;
uniform vec2 u_scale;        // video pixels per window pixel
uniform float u_top;         // the window's height
uniform float u_alpha;
out vec4 o_colour;
void main() {
  ivec2 pixel = ivec2(vec2(gl_FragCoord.x, u_top - gl_FragCoord.y) * u_scale);
#if ARKIOSK_FORMAT == 0
  vec3 rgb = texelFetch(u_plane0, pixel, 0).rgb;
#elif ARKIOSK_FORMAT == 3
  vec4 pair = texelFetch(u_plane0, ivec2(pixel.x / 2, pixel.y), 0);
  float y = (pixel.x % 2 == 0) ? pair.r : pair.b;
  vec3 rgb = clamp(u_yuv_matrix * (vec3(y, pair.g, pair.a) - u_yuv_offset), 0.0, 1.0);
#else
  ivec2 c = pixel / 2;
  float y = texelFetch(u_plane0, pixel, 0).r;
#if ARKIOSK_FORMAT == 1
  vec2 cbcr = texelFetch(u_plane1, c, 0).rg;
#else
  vec2 cbcr = vec2(texelFetch(u_plane1, c, 0).r, texelFetch(u_plane2, c, 0).r);
#endif
  vec3 rgb = clamp(u_yuv_matrix * (vec3(y, cbcr) - u_yuv_offset), 0.0, 1.0);
#endif
  o_colour = vec4(rgb, u_alpha);
}
