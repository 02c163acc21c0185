#version 300 es
// The shadows' mask (shadow_receive.frag's alpha at every other pixel a side), sampled
// bilinearly at each pixel: mask texel i holds window pixel 2i, so the pixel centred at
// window x reads at x / 2 + 0.25 texels. Output as (0, 0, 0, a), blended to darken by
// a. No discard where a is 0: that blend leaves the pixel as it was, and a software
// rasteriser pays more for the branch than for the blend.
precision highp float;
uniform sampler2D u_mask;
uniform vec2 u_mask_size;
in vec2 v_window;
out vec4 o_colour;
void main() { o_colour = vec4(0.0, 0.0, 0.0, texture(u_mask, (v_window * 0.5 + 0.25) / u_mask_size).r); }
