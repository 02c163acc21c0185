#version 300 es
// The camera frame behind everything. Texture row 0 is the image's top row.
precision mediump float;
uniform sampler2D u_video;
uniform vec2 u_viewport;
uniform float u_alpha;
out vec4 o_colour;
void main() {
  vec2 uv = vec2(gl_FragCoord.x / u_viewport.x, 1.0 - gl_FragCoord.y / u_viewport.y);
  o_colour = vec4(texture(u_video, uv).rgb, u_alpha);
}
