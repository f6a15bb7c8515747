#version 330 core
// Shaded body mesh. World frame -> OpenCV camera frame (u_view) -> clip (u_proj).
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in int a_part;
uniform mat4 u_view;
uniform mat4 u_proj;
out vec3 v_normal_cam;
out vec3 v_pos_cam;
flat out int v_part;
void main() {
  vec4 p = u_view * vec4(a_position, 1.0);
  v_pos_cam = p.xyz;
  v_normal_cam = mat3(u_view) * a_normal;
  v_part = a_part;
  gl_Position = u_proj * p;
}
