#version 300 es
// The overlay's glyphs: the atlas holds each pixel's coverage (stb_truetype's bitmap),
// which scales the premultiplied colour.
precision mediump float;
uniform mediump sampler2D u_atlas;
in vec2 v_uv;
in vec4 v_colour;
out vec4 o_colour;
void main() { o_colour = v_colour * texture(u_atlas, v_uv).r; }
