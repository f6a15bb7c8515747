#version 330 core
// Two lights fixed to the camera plus a hemisphere ambient; double-sided.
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
  if (dot(n, view_dir) < 0.0) n = -n;
  vec3 base = u_color;
  if (u_color_by_part != 0) base = u_palette[clamp(v_part, 0, 11)];
  // Camera frame is OpenCV: x right, y down, z forward.
  vec3 key = normalize(vec3(-0.4, -0.6, -0.7));
  vec3 fill = normalize(vec3(0.6, -0.1, -0.8));
  float up = 0.5 * (1.0 - n.y);
  vec3 ambient = mix(vec3(0.22, 0.21, 0.20), vec3(0.38, 0.39, 0.42), up);
  float d1 = max(dot(n, key), 0.0);
  float d2 = max(dot(n, fill), 0.0);
  vec3 h = normalize(key + view_dir);
  float spec = pow(max(dot(n, h), 0.0), 32.0) * 0.18;
  float rim = pow(1.0 - max(dot(n, view_dir), 0.0), 3.0) * 0.15;
  vec3 c = base * (ambient + 0.75 * d1 + 0.25 * d2) + vec3(spec + rim);
  frag_color = vec4(pow(c, vec3(1.0 / 1.1)), 1.0);
}
