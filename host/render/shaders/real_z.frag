#version 300 es
// Soft occlusion with registered models: the real meshes' camera Z into a float target,
// which the virtual objects then sample (lit.frag). 0 where no real object is.
precision highp float;
in vec3 v_normal;
in float v_z;
out vec4 o_z;
void main() { o_z = vec4(v_z, 0.0, 0.0, 1.0); }
