#version 300 es
// glTF meshes under PBR: mesh.vert's transforms plus the look's attributes.
uniform mat4 u_projection;
uniform mat4 u_model_view;
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_colour;
out vec3 v_normal;  // camera frame
out vec3 v_view;    // the camera-frame position, metres
out float v_z;
out vec2 v_uv;
out vec4 v_colour;
void main() {
  vec4 p = u_model_view * vec4(a_position, 1.0);
  v_normal = mat3(u_model_view) * a_normal;
  v_view = p.xyz;
  v_z = p.z;
  v_uv = a_uv;
  v_colour = a_colour;
  gl_Position = u_projection * p;
}
