#version 300 es
// The overlay's filled rectangles (panels, bars), premultiplied for ONE, ONE_MINUS_SRC_ALPHA.
precision mediump float;
in vec2 v_uv;
in vec4 v_colour;
out vec4 o_colour;
void main() { o_colour = v_colour; }
