#version 300 es
// Overlay lines: the wireframe of registered real models (Fig. 4.1) and bounding boxes.
precision mediump float;
uniform vec3 u_colour;
out vec4 o_colour;
void main() { o_colour = vec4(u_colour, 1.0); }
