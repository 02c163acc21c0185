#version 300 es
// Depth only: the shadow map is the depth buffer of this pass (shadow_map.vert puts the
// distance along the light in it, linearly).
precision mediump float;
out vec4 o_colour;
void main() { o_colour = vec4(0.0); }
