#version 330 core
// Screen-space point splats. Colour: 0 uniform, 1 by index (colour map), 2 by part.
layout(location = 0) in vec3 a_position;
layout(location = 1) in int a_part;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_size_px;
uniform int u_coloring;
uniform int u_count;
uniform vec3 u_color;
uniform vec3 u_palette[12];
uniform float u_lift_m;  // moves each point towards the camera (metres) so points on a surface stay visible
out vec3 v_color;
vec3 colour_map(float t) {
  // A smooth blue -> cyan -> green -> yellow -> red ramp.
  t = clamp(t, 0.0, 1.0);
  vec3 c = vec3(0.0);
  c.r = clamp(1.5 - abs(4.0 * t - 3.0), 0.0, 1.0);
  c.g = clamp(1.5 - abs(4.0 * t - 2.0), 0.0, 1.0);
  c.b = clamp(1.5 - abs(4.0 * t - 1.0), 0.0, 1.0);
  return c;
}
void main() {
  vec4 p = u_view * vec4(a_position, 1.0);
  p.xyz -= normalize(p.xyz) * u_lift_m;
  gl_Position = u_proj * p;
  gl_PointSize = u_size_px;
  if (u_coloring == 1)
    v_color = colour_map(float(gl_VertexID) / float(max(u_count - 1, 1)));
  else if (u_coloring == 2)
    v_color = u_palette[clamp(a_part, 0, 11)];
  else
    v_color = u_color;
}
