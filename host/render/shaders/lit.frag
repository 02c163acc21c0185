#version 300 es
// Virtual objects: a head light (the light sits at the camera), or flat colour when
// u_unlit is set (tests read the colour as a coverage mask).
precision highp float;
uniform vec3 u_colour;
uniform bool u_unlit;
in vec3 v_normal;
out vec4 o_colour;
void main() {
  float lambert = abs(normalize(v_normal).z);
  vec3 c = u_unlit ? u_colour : u_colour * (0.25 + 0.75 * lambert);
  o_colour = vec4(c, 1.0);
}
