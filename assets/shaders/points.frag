#version 330 core
// Round splat shaded as a small sphere facing the camera.
in vec3 v_color;
uniform int u_shade;
out vec4 frag_color;
void main() {
  vec2 q = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(q, q);
  if (r2 > 1.0) discard;
  float shade = 1.0;
  if (u_shade != 0) {
    vec3 n = vec3(q.x, q.y, sqrt(1.0 - r2));
    shade = 0.55 + 0.45 * max(dot(n, normalize(vec3(-0.3, 0.4, 0.85))), 0.0);
  }
  frag_color = vec4(v_color * shade, 1.0);
}
