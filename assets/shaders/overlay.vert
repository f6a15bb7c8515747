#version 330 core
// Overlay lines and points (joints, skeleton, keypoints) with per-vertex colours.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_color;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_size_px;
out vec3 v_color;
void main() {
  gl_Position = u_proj * u_view * vec4(a_position, 1.0);
  gl_PointSize = u_size_px;
  v_color = a_color;
}
