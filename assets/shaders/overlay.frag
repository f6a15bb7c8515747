#version 330 core
in vec3 v_color;
uniform int u_round;
out vec4 frag_color;
void main() {
  if (u_round != 0) {
    vec2 q = gl_PointCoord * 2.0 - 1.0;
    if (dot(q, q) > 1.0) discard;
  }
  frag_color = vec4(v_color, 1.0);
}
