#version 300 es
// Meshes in the camera frame: u_model_view is T_camera_object, u_projection the GL
// projection that reproduces Eq. 1 (core/gl_projection.hpp).
uniform mat4 u_projection;
uniform mat4 u_model_view;
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
out vec3 v_normal;
out float v_z;       // camera-space Z, metres
out vec3 v_object;   // the object-space position, for procedural materials
void main() {
  vec4 p = u_model_view * vec4(a_position, 1.0);
  v_normal = mat3(u_model_view) * a_normal;
  v_z = p.z;
  v_object = a_position;
  gl_Position = u_projection * p;
}
