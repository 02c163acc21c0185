#version 300 es
// Reads the depth buffer back: GLES cannot glReadPixels depth, so a pass copies the
// stored window depth into a float colour target.
precision highp float;
uniform highp sampler2D u_depth_buffer;
out vec4 o_depth;
void main() {
  o_depth = vec4(texelFetch(u_depth_buffer, ivec2(gl_FragCoord.xy), 0).r, 0.0, 0.0, 1.0);
}
