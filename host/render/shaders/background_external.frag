#version 300 es
// The camera frame imported from a dmabuf (EGL_EXT_image_dma_buf_import): the driver
// samples it, YUV included, from the colour-space hints given at import.
#extension GL_OES_EGL_image_external_essl3 : require
precision highp float;  // mediump (fp16) uv would duplicate or drop rows at 1080 lines
uniform highp samplerExternalOES u_video;
uniform vec2 u_viewport;
uniform float u_alpha;
out vec4 o_colour;
void main() {
  vec2 uv = vec2(gl_FragCoord.x / u_viewport.x, 1.0 - gl_FragCoord.y / u_viewport.y);
  o_colour = vec4(texture(u_video, uv).rgb, u_alpha);
}
