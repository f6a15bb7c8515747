#include "render/layers.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace pd::render {

DrawContext DrawContext::from_camera(const Camera& cam, float near_m, float far_m) {
  DrawContext dc;
  dc.camera = cam;
  dc.near_m = near_m;
  dc.far_m = far_m;
  dc.view = view_matrix(cam);
  dc.proj = projection_matrix(cam, near_m, far_m);
  return dc;
}

const std::array<glm::vec3, 12>& part_palette() {
  // Torso, head, left/right hand, left/right foot, left/right arm, left/right leg, spare.
  // Left parts warm, right parts cool; the torso differs from the default body colour.
  static const std::array<glm::vec3, 12> p = {{{0.95f, 0.72f, 0.25f},
                                               {0.95f, 0.55f, 0.50f},
                                               {0.85f, 0.25f, 0.25f},
                                               {0.25f, 0.35f, 0.85f},
                                               {0.75f, 0.30f, 0.15f},
                                               {0.15f, 0.45f, 0.70f},
                                               {0.90f, 0.40f, 0.35f},
                                               {0.35f, 0.55f, 0.95f},
                                               {0.80f, 0.35f, 0.70f},
                                               {0.30f, 0.75f, 0.55f},
                                               {0.60f, 0.60f, 0.60f},
                                               {0.40f, 0.40f, 0.40f}}};
  return p;
}

namespace {
void set_palette(ShaderProgram& p) {
  p.set_vec3_array("u_palette[0]", &part_palette()[0].x, static_cast<int>(part_palette().size()));
}
}  // namespace

// ------------------------------------------------------------------ mesh
void MeshLayer::set_geometry(const std::vector<float>& positions, const std::vector<float>& normals) {
  ++version_;
  if (positions.size() % 3 != 0 || normals.size() != positions.size())
    throw_error("MeshLayer::set_geometry", "expected positions and normals of equal size V*3, got " +
                                               std::to_string(positions.size()) + " and " +
                                               std::to_string(normals.size()));
  positions_.set(positions);
  normals_.set(normals);
  if (orientation_stale_) positions_copy_ = positions;  // new faces: test the winding once at draw
  num_vertices_ = positions.size() / 3;
}

double signed_volume(const std::vector<float>& v, const std::vector<unsigned>& f, double* area) {
  double vol = 0.0, a = 0.0;
  const size_t nv = v.size() / 3;
  for (size_t t = 0; t + 2 < f.size(); t += 3) {
    if (f[t] >= nv || f[t + 1] >= nv || f[t + 2] >= nv) continue;
    const glm::dvec3 p(v[f[t] * 3], v[f[t] * 3 + 1], v[f[t] * 3 + 2]);
    const glm::dvec3 q(v[f[t + 1] * 3], v[f[t + 1] * 3 + 1], v[f[t + 1] * 3 + 2]);
    const glm::dvec3 r(v[f[t + 2] * 3], v[f[t + 2] * 3 + 1], v[f[t + 2] * 3 + 2]);
    vol += glm::dot(p, glm::cross(q, r)) / 6.0;
    a += 0.5 * glm::length(glm::cross(q - p, r - p));
  }
  if (area) *area = a;
  return vol;
}

std::vector<float> vertex_normals(const std::vector<float>& v, const std::vector<unsigned>& f) {
  std::vector<float> n(v.size(), 0.0f);
  const size_t nv = v.size() / 3;
  for (size_t t = 0; t + 2 < f.size(); t += 3) {
    const unsigned a = f[t], b = f[t + 1], c = f[t + 2];
    if (a >= nv || b >= nv || c >= nv) continue;
    const glm::vec3 p(v[a * 3], v[a * 3 + 1], v[a * 3 + 2]), q(v[b * 3], v[b * 3 + 1], v[b * 3 + 2]),
        r(v[c * 3], v[c * 3 + 1], v[c * 3 + 2]);
    const glm::vec3 fn = glm::cross(q - p, r - p);  // length = 2 * area: area weighting
    for (unsigned i : {a, b, c})
      for (int k = 0; k < 3; ++k) n[i * 3 + k] += fn[k];
  }
  for (size_t i = 0; i < nv; ++i) {
    glm::vec3 x(n[i * 3], n[i * 3 + 1], n[i * 3 + 2]);
    const float len = glm::length(x);
    x = len > 1e-20f ? x / len : glm::vec3(0, 1, 0);
    for (int k = 0; k < 3; ++k) n[i * 3 + k] = x[k];
  }
  return n;
}

void MeshLayer::update_orientation() {
  orientation_stale_ = false;
  orientation_ = 0;
  if (faces_copy_.empty() || positions_copy_.empty()) return;
  double area = 0.0;
  const double vol = signed_volume(positions_copy_, faces_copy_, &area);
  // Closed meshes have |volume| well above zero relative to their area^(3/2); open or
  // inconsistently wound ones are drawn double-sided without culling.
  const double scale = std::pow(std::max(area, 1e-12), 1.5);
  if (std::abs(vol) > 0.01 * scale) orientation_ = vol > 0 ? 1 : -1;
  positions_copy_.clear();
  positions_copy_.shrink_to_fit();
}

void MeshLayer::set_faces(const std::vector<unsigned>& faces) {
  ++version_;
  if (faces.size() % 3 != 0) throw_error("MeshLayer::set_faces", "expected F*3 indices");
  indices_.set(faces);
  num_indices_ = faces.size();
  faces_copy_ = faces;
  orientation_stale_ = true;
}

void MeshLayer::set_parts(const std::vector<int>& parts) {
  ++version_;
  parts_.set(parts);
}

void MeshLayer::draw(const DrawContext& dc) {
  if (!visible || empty()) return;
  if (!program_) program_ = std::make_unique<ShaderProgram>("mesh.vert", "mesh.frag");
  if (orientation_stale_) update_orientation();
  vao_.bind();
  positions_.bind_and_upload();
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  normals_.bind_and_upload();
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  const bool have_parts = parts_.bytes() == num_vertices_ * sizeof(int);
  if (have_parts) {
    parts_.bind_and_upload();
    glEnableVertexAttribArray(2);
    glVertexAttribIPointer(2, 1, GL_INT, 0, nullptr);
  } else {
    glDisableVertexAttribArray(2);
    glVertexAttribI1i(2, 0);
  }
  indices_.bind_and_upload();
  program_->use();
  program_->set("u_view", dc.view);
  program_->set("u_proj", dc.proj);
  program_->set("u_color", color);
  program_->set("u_color_by_part", (color_by_part && have_parts) ? 1 : 0);
  set_palette(*program_);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  // The OpenCV camera frame is the GL eye frame turned 180 degrees about x (a rotation, no
  // mirror), so screen winding is the usual one: CCW-outward meshes keep GL_CCW front faces.
  if (cull_back_faces && orientation_ != 0) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(orientation_ > 0 ? GL_CCW : GL_CW);
  } else {
    glDisable(GL_CULL_FACE);
  }
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(num_indices_), GL_UNSIGNED_INT, nullptr);
  glDisable(GL_CULL_FACE);
  glFrontFace(GL_CCW);
  glBindVertexArray(0);
}

// ------------------------------------------------------------------ points
void PointLayer::set_points(const std::vector<float>& xyz) {
  ++version_;
  if (xyz.size() % 3 != 0) throw_error("PointLayer::set_points", "expected N*3 floats");
  positions_.set(xyz);
  count_ = xyz.size() / 3;
}

void PointLayer::set_parts(const std::vector<int>& parts) {
  ++version_;
  parts_.set(parts);
  parts_count_ = parts.size();
}

void PointLayer::draw(const DrawContext& dc) {
  if (!visible || count_ == 0) return;
  if (!program_) program_ = std::make_unique<ShaderProgram>("points.vert", "points.frag");
  vao_.bind();
  positions_.bind_and_upload();
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  const bool have_parts = parts_count_ == count_;
  if (have_parts) {
    parts_.bind_and_upload();
    glEnableVertexAttribArray(1);
    glVertexAttribIPointer(1, 1, GL_INT, 0, nullptr);
  } else {
    glDisableVertexAttribArray(1);
    glVertexAttribI1i(1, 0);
  }
  program_->use();
  program_->set("u_view", dc.view);
  program_->set("u_proj", dc.proj);
  program_->set("u_size_px", std::max(1.0f, size_px));
  PointColoring mode = coloring;
  if (mode == PointColoring::Part && !have_parts) mode = PointColoring::Index;
  program_->set("u_coloring", static_cast<int>(mode));
  program_->set("u_count", static_cast<int>(count_));
  program_->set("u_color", color);
  program_->set("u_shade", shaded ? 1 : 0);
  program_->set("u_lift_m", lift_m);
  set_palette(*program_);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(count_));
  glBindVertexArray(0);
}

// ------------------------------------------------------------------ image backdrop
void ImageLayer::set_image(int width, int height, std::vector<uint8_t> rgba) {
  ++version_;
  if (width <= 0 || height <= 0 || rgba.size() != static_cast<size_t>(width) * height * 4)
    throw_error("ImageLayer::set_image", "expected width*height*4 RGBA bytes");
  texture_.set(width, height, std::move(rgba));
}

void ImageLayer::draw(const glm::vec4& r, int viewport_w, int viewport_h) {
  if (!visible || empty()) return;
  if (!program_) program_ = std::make_unique<ShaderProgram>("image.vert", "image.frag");
  // Two triangles: (pixel x, pixel y, u, v); v = 0 is the top row of the image.
  const std::vector<float> quad = {r.x, r.y, 0, 0, r.z, r.y, 1, 0, r.z, r.w, 1, 1,
                                   r.x, r.y, 0, 0, r.z, r.w, 1, 1, r.x, r.w, 0, 1};
  quad_.set(quad);
  vao_.bind();
  quad_.bind_and_upload();
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 4 * sizeof(float), reinterpret_cast<void*>(2 * sizeof(float)));
  texture_.bind_and_upload(0);
  program_->use();
  program_->set("u_image", 0);
  program_->set("u_viewport", glm::vec2(viewport_w, viewport_h));
  program_->set("u_opacity", opacity);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(GL_TRIANGLES, 0, 6);
  glDisable(GL_BLEND);
  glBindVertexArray(0);
}

// ------------------------------------------------------------------ overlay
void OverlayLayer::set_points(const std::vector<float>& xyz, const std::vector<float>& rgb) {
  ++version_;
  if (xyz.size() % 3 != 0 || rgb.size() != xyz.size())
    throw_error("OverlayLayer::set_points", "expected N*3 positions and N*3 colours");
  point_xyz_.set(xyz);
  point_rgb_.set(rgb);
  num_points_ = xyz.size() / 3;
}

void OverlayLayer::set_lines(const std::vector<float>& xyz, const std::vector<float>& rgb) {
  ++version_;
  if (xyz.size() % 6 != 0 || rgb.size() != xyz.size())
    throw_error("OverlayLayer::set_lines", "expected 2 vertices (6 floats) per line and one colour per vertex");
  line_xyz_.set(xyz);
  line_rgb_.set(rgb);
  num_line_vertices_ = xyz.size() / 3;
}

void OverlayLayer::draw(const DrawContext& dc) {
  if (!visible || (num_points_ == 0 && num_line_vertices_ == 0)) return;
  if (!program_) program_ = std::make_unique<ShaderProgram>("overlay.vert", "overlay.frag");
  program_->use();
  program_->set("u_view", dc.view);
  program_->set("u_proj", dc.proj);
  program_->set("u_size_px", point_size_px);
  if (on_top)
    glDisable(GL_DEPTH_TEST);
  else
    glEnable(GL_DEPTH_TEST);
  if (num_line_vertices_) {
    line_vao_.bind();
    line_xyz_.bind_and_upload();
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    line_rgb_.bind_and_upload();
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    program_->set("u_round", 0);
    GLfloat range[2] = {1, 1};
    glGetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, range);
    glLineWidth(std::clamp(line_width_px, range[0], range[1]));
    glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(num_line_vertices_));
    glLineWidth(1.0f);
  }
  if (num_points_) {
    point_vao_.bind();
    point_xyz_.bind_and_upload();
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    point_rgb_.bind_and_upload();
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    program_->set("u_round", 1);
    glEnable(GL_PROGRAM_POINT_SIZE);
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(num_points_));
  }
  glBindVertexArray(0);
  glEnable(GL_DEPTH_TEST);
}

// ------------------------------------------------------------------ scene
}  // namespace pd::render
