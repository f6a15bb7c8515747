#include "ui/viewport.h"

#include <imgui.h>

#include <cmath>

#include "render/body_view.h"
#include "render/framebuffer.h"

namespace pd::ui {

void Viewport::sync(AppState& s, const Rect& r) {
  render::Scene& sc = scene_;
  if (s.body.get() != body_) {
    body_ = s.body.get();
    pose_version_ = ~0ul;
    if (body_) {
      sc.body.set_faces(body_->faces());
      sc.body.set_parts(body_->parts());
      sc.points.set_parts(s.drape_parts);
    }
  }
  if (body_ && pose_version_ != s.pose_version) {
    pose_version_ = s.pose_version;
    sc.body.set_geometry(s.posed.vertices, s.posed.normals);
    sc.points.set_points(s.drape_points);
    render::set_skeleton_overlay(sc.overlay, s.posed.joints);
  }
  if (body_ && s.frame_camera && !s.posed.vertices.empty() && r.w > 0 && r.h > 0) {
    glm::vec3 lo, hi;
    render::bounds(s.posed.vertices, lo, hi);
    s.camera.frame(lo, hi, r.w / r.h, 1.1f);
    s.frame_camera = false;
  }
  const ViewOptions& v = s.view;
  sc.body.visible = v.show_body && body_;
  sc.body.color_by_part = v.color_body_by_part;
  sc.points.visible = v.show_points && body_;
  sc.points.size_px = v.point_size_px;
  sc.points.coloring = v.point_coloring;
  sc.overlay.visible = v.show_skeleton && body_;
  sc.background = {v.background[0], v.background[1], v.background[2]};
}

void Viewport::handle_input(AppState& s, const Rect& r) {
  ImGuiIO& io = ImGui::GetIO();
  const bool over = r.contains(io.MousePos.x, io.MousePos.y) && !io.WantCaptureMouse;
  const bool any_down = ImGui::IsMouseDown(0) || ImGui::IsMouseDown(1) || ImGui::IsMouseDown(2);
  if (!any_down) dragging_ = false;
  if (over && (ImGui::IsMouseClicked(0) || ImGui::IsMouseClicked(1) || ImGui::IsMouseClicked(2))) dragging_ = true;
  if (dragging_) {
    const ImVec2 d = io.MouseDelta;
    if (ImGui::IsMouseDown(1) || ImGui::IsMouseDown(2) || (ImGui::IsMouseDown(0) && io.KeyShift))
      s.camera.pan(d.x, d.y, static_cast<int>(r.h));
    else if (ImGui::IsMouseDown(0))
      s.camera.orbit(d.x, d.y);
  }
  if (over && io.MouseWheel != 0.0f) s.camera.zoom(io.MouseWheel);
}

void Viewport::draw(AppState& s, const Rect& r, float sx, float sy, int fb_height) {
  const int x = static_cast<int>(std::lround(r.x * sx));
  const int w = static_cast<int>(std::lround(r.w * sx));
  const int h = static_cast<int>(std::lround(r.h * sy));
  const int y = fb_height - static_cast<int>(std::lround(r.y * sy)) - h;  // GL: from the bottom
  if (w <= 0 || h <= 0) return;
  scene_.draw(s.camera.pinhole(w, h), x, y, w, h, /*clear=*/false);  // the window was cleared in its colour
  if (!s.save_view_path.empty()) {
    const std::string path = s.save_view_path;
    s.save_view_path.clear();
    guarded(s, "Saving the viewport", [&] {
      render::save_png(render::read_pixels(x, y, w, h), path);
      log_info("viewport saved to ", path);
    });
  }
  if (!s.render_request.path.empty()) {
    const AppState::RenderRequest req = s.render_request;
    s.render_request = {};
    guarded(s, "Rendering " + req.path, [&] {
      render::save_png(render_offscreen(s, req.width, req.height), req.path);
      log_info("rendered ", req.width, "x", req.height, " to ", req.path);
    });
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
}

render::RgbaImage Viewport::render_offscreen(AppState& s, int width, int height, int samples) {
  render::Framebuffer fb(width, height, samples);
  fb.bind();
  scene_.draw(s.camera.pinhole(width, height), 0, 0, width, height);
  render::RgbaImage img = fb.read();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return img;
}

}  // namespace pd::ui
