#version 330 core
// Image backdrop: a quad given in viewport pixel-edge coordinates (x right, y down).
layout(location = 0) in vec2 a_pixel;
layout(location = 1) in vec2 a_uv;
uniform vec2 u_viewport;
out vec2 v_uv;
void main() {
  vec2 ndc = vec2(2.0 * a_pixel.x / u_viewport.x - 1.0, 1.0 - 2.0 * a_pixel.y / u_viewport.y);
  gl_Position = vec4(ndc, 1.0, 1.0);  // far plane: everything 3D draws over it
  v_uv = a_uv;
}
