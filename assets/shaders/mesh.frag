#version 330 core
// Two lights fixed to the camera plus a hemisphere ambient; double-sided.
// Kept cheap: on llvmpipe the fragment shader is most of a frame's cost.
in vec3 v_normal_cam;
in vec3 v_pos_cam;
flat in int v_part;
uniform vec3 u_color;
uniform int u_color_by_part;
uniform vec3 u_palette[12];
out vec4 frag_color;
void main() {
  vec3 n = normalize(v_normal_cam);
  vec3 view_dir = normalize(-v_pos_cam);  // camera frame: the camera sits at the origin
  float nv = dot(n, view_dir);
  if (nv < 0.0) { n = -n; nv = -nv; }
  vec3 base = u_color_by_part != 0 ? u_palette[clamp(v_part, 0, 11)] : u_color;
  // Camera frame is OpenCV: x right, y down, z forward.
  const vec3 key = vec3(-0.3578, -0.5367, -0.7644);  // normalize(-0.4, -0.6, -0.85): upper left, front
  const vec3 fill = vec3(0.5970, -0.0995, -0.7960);  // normalize(0.6, -0.1, -0.8)
  float up = 0.5 - 0.5 * n.y;
  vec3 ambient = mix(vec3(0.24, 0.23, 0.22), vec3(0.40, 0.41, 0.44), up);
  float d1 = max(dot(n, key), 0.0);
  float d2 = max(dot(n, fill), 0.0);
  float s = max(dot(n, normalize(key + view_dir)), 0.0);
  s *= s; s *= s; s *= s; s *= s; s *= s;  // ^32
  float r = 1.0 - nv;
  vec3 c = base * (ambient + 0.78 * d1 + 0.25 * d2) + vec3(0.16 * s + 0.14 * r * r * r);
  frag_color = vec4(c, 1.0);
}
