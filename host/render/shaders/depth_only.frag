#version 300 es
// Real objects in model-based occlusion: depth only (the paper's "draw it in black";
// colour writes are masked off while this runs).
precision mediump float;
out vec4 o_colour;
void main() { o_colour = vec4(0.0); }
