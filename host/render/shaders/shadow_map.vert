#version 300 es
// The virtual objects seen from the light: u_light_from_object carries object points
// into the light's frame (x, y across the beam, z along it, metres); u_light_box maps
// its x, y extents to clip space and u_light_depth its z extent, linearly, to depth.
uniform mat4 u_light_from_object;
uniform vec4 u_light_box;  // x0, y0, 2 / width, 2 / height
uniform vec2 u_light_depth;  // z0, 1 / depth range: beyond the range is clipped
layout(location = 0) in vec3 a_position;
void main() {
  vec4 p = u_light_from_object * vec4(a_position, 1.0);
  gl_Position = vec4((p.x - u_light_box.x) * u_light_box.z - 1.0, (p.y - u_light_box.y) * u_light_box.w - 1.0,
                     (p.z - u_light_depth.x) * u_light_depth.y * 2.0 - 1.0, 1.0);
}
