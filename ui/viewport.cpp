#include "ui/viewport.h"

#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "render/body_view.h"
#include "render/framebuffer.h"
#include "ui/panels.h"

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
  if (outfit_version_ != s.outfit.points_version) {
    outfit_version_ = s.outfit.points_version;
    sc.outfit.set_points(s.outfit.points);
  }
  if (dataset_version_ != s.dataset.frame_version) {
    dataset_version_ = s.dataset.frame_version;
    const GarmentFrame& f = s.dataset.frame;
    const std::vector<unsigned> faces(f.faces.begin(), f.faces.end());
    sc.garment.set_faces(faces);
    sc.garment.set_geometry(f.vertices, render::vertex_normals(f.vertices, faces));
    sc.garment_points.set_points(f.points);
  }
  const PhotoOverlays& sv = s.overlays;
  const bool all = session_version_ != sv.version;
  if (all) {
    session_version_ = sv.version;
    if (!sv.image_rgba.empty()) {
      sc.backdrop.set_image(sv.image_width, sv.image_height, sv.image_rgba);
      sc.backdrop.camera = sv.camera;
    }
  }
  if (all || mask_version_ != sv.mask_version) {
    mask_version_ = sv.mask_version;
    if (!sv.mask_rgba.empty()) {
      sc.mask.set_image(sv.image_width, sv.image_height, sv.mask_rgba);
      sc.mask.camera = sv.camera;
    }
  }
  if (all || keypoints_version_ != sv.keypoints_version) {
    keypoints_version_ = sv.keypoints_version;
    std::vector<float> rgb;
    for (size_t i = 0; i < sv.keypoints_world.size() / 3; ++i) {
      const float c = sv.keypoints_px.size() > i * 3 + 2 ? sv.keypoints_px[i * 3 + 2] : 1.0f;
      if (static_cast<int>(i) == sv.selected_keypoint)
        rgb.insert(rgb.end(), {1.0f, 1.0f, 0.2f});  // the picked one: yellow
      else
        rgb.insert(rgb.end(), {1.0f, 0.25f + 0.6f * (1.0f - c), 0.9f});  // magenta, paler when less confident
    }
    sc.keypoints.set_points(sv.keypoints_world, rgb);
    std::vector<float> line_rgb;
    for (size_t i = 0; i < sv.keypoint_lines_world.size() / 3; ++i) line_rgb.insert(line_rgb.end(), {0.3f, 0.9f, 1.0f});
    sc.keypoints.set_lines(sv.keypoint_lines_world, line_rgb);
  }
  // The live neural render (ui/neural_view.h): requested at the viewport's camera, shown over the body.
  const Camera neural_view = view_camera(s, std::max(1, int(std::lround(r.w))), std::max(1, int(std::lround(r.h))));
  update_neural(s, neural_view, std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count());
  if (neural_version_ != s.neural.image_version) {
    neural_version_ = s.neural.image_version;
    if (!s.neural.image.empty() && s.neural.image.channels == 4) {
      sc.neural.set_image(s.neural.image.width, s.neural.image.height, s.neural.image.data);
      sc.neural.camera = s.neural.image_camera;
    }
  }
  const ViewOptions& v = s.view;
  const bool has_image = !s.overlays.image_rgba.empty();
  sc.backdrop.visible = has_image && s.overlays.show_image && image_view(s);
  sc.mask.visible = sc.backdrop.visible && s.overlays.show_mask && !s.overlays.mask_rgba.empty();
  sc.mask.opacity = s.overlays.mask_alpha;
  sc.keypoints.visible = has_image && s.overlays.show_keypoints && image_view(s);
  sc.keypoints.point_size_px = 7.0f;
  const bool neural = neural_active(s) && !s.neural.image.empty();
  sc.neural.visible = neural;
  sc.outfit.visible = v.show_outfit && !s.outfit.points.empty() && !neural_active(s);
  sc.outfit.size_px = v.point_size_px;
  sc.outfit.coloring = render::PointColoring::Uniform;
  sc.outfit.color = {0.95f, 0.55f, 0.15f};
  const bool dataset_shown = s.dataset.opened && !s.dataset.frame.vertices.empty();
  sc.garment.visible = dataset_shown && s.dataset.show_garment;
  sc.garment.color = {0.25f, 0.62f, 0.78f};
  sc.garment_points.visible = dataset_shown && s.dataset.show_points;
  sc.garment_points.size_px = std::max(1.0f, v.point_size_px - 1.0f);
  sc.garment_points.coloring = render::PointColoring::Uniform;
  sc.garment_points.color = {0.10f, 0.30f, 0.55f};
  // Mask / Keypoints in the image view: the photo alone is edited (no body, outfit or skeleton over it).
  const bool editing = image_view(s) && (s.current_step == Step::Mask || s.current_step == Step::Keypoints);
  if (editing) sc.outfit.visible = sc.garment.visible = sc.garment_points.visible = sc.neural.visible = false;
  sc.body.visible = v.show_body && body_ && !editing;
  sc.body.color_by_part = v.color_body_by_part;
  sc.points.visible = v.show_points && body_ && !editing;
  sc.points.size_px = v.point_size_px;
  sc.points.coloring = v.point_coloring;
  sc.overlay.visible = v.show_skeleton && body_ && !editing;
  sc.background = {v.background[0], v.background[1], v.background[2]};
}

bool Viewport::image_view(const AppState& s) { return s.view.image_view && !s.overlays.image_rgba.empty(); }

Camera Viewport::view_camera(const AppState& s, int w, int h) const {
  return image_view(s) ? scene_.backdrop.camera : s.camera.pinhole(w, h);
}

glm::vec2 Viewport::window_to_image(const Camera& c, const Rect& r, float wx, float wy) {
  glm::vec4 rect;
  render::fit_to_viewport(c, std::max(1, int(std::lround(r.w))), std::max(1, int(std::lround(r.h))), &rect);
  const float sx = (rect.z - rect.x) / c.width, sy = (rect.w - rect.y) / c.height;
  return {(wx - r.x - rect.x) / sx - 0.5f, (wy - r.y - rect.y) / sy - 0.5f};
}

glm::vec2 Viewport::image_to_window(const Camera& c, const Rect& r, float u, float v) {
  glm::vec4 rect;
  render::fit_to_viewport(c, std::max(1, int(std::lround(r.w))), std::max(1, int(std::lround(r.h))), &rect);
  const float sx = (rect.z - rect.x) / c.width, sy = (rect.w - rect.y) / c.height;
  return {r.x + rect.x + (u + 0.5f) * sx, r.y + rect.y + (v + 0.5f) * sy};
}

void Viewport::handle_photo_input(AppState& s, const Rect& r) {
  const PhotoInputs& ph = s.photo;
  const MaskEdit& p = s.mask_edit;
  const bool mask_step = s.current_step == Step::Mask;
  const bool kp_step = s.current_step == Step::Keypoints;
  if ((!mask_step && !kp_step) || ph.rgb.empty() || s.overlays.image_width != ph.width) return;
  const Camera& c = scene_.backdrop.camera;
  ImGuiIO& io = ImGui::GetIO();
  const bool over = r.contains(io.MousePos.x, io.MousePos.y) && !io.WantCaptureMouse;
  const glm::vec2 uv = window_to_image(c, r, io.MousePos.x, io.MousePos.y);
  const float px_per_window = c.width / std::max(1.0f, image_to_window(c, r, float(c.width), 0).x -
                                                          image_to_window(c, r, 0, 0).x);
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  if (over && ImGui::IsMouseClicked(0)) {
    dragging_ = true;
    if (mask_step) mask_tool_press(s, uv.x, uv.y);
    else keypoint_press(s, uv.x, uv.y, 10.0f * px_per_window);
  } else if (dragging_ && ImGui::IsMouseDown(0)) {
    if (mask_step) mask_tool_drag(s, uv.x, uv.y);
    else keypoint_drag(s, uv.x, uv.y);
  } else if (dragging_) {
    dragging_ = false;
    if (mask_step) mask_tool_release(s, uv.x, uv.y);
    else keypoint_release(s);
  }
  if (mask_step && p.box_dragging) {
    const glm::vec2 a = image_to_window(c, r, float(p.box[0]), float(p.box[1]));
    const glm::vec2 b = image_to_window(c, r, float(p.box[2]), float(p.box[3]));
    dl->AddRect(ImVec2(a.x, a.y), ImVec2(b.x, b.y), IM_COL32(255, 220, 60, 255), 0.0f, 0, 2.0f);
  } else if (mask_step && over && p.tool != MaskTool::Box) {
    dl->AddCircle(io.MousePos, p.brush_px / px_per_window,
                  p.tool == MaskTool::Foreground ? IM_COL32(60, 230, 100, 255) : IM_COL32(240, 80, 80, 255), 32, 1.5f);
  }
}

void Viewport::handle_input(AppState& s, const Rect& r) {
  if (image_view(s)) {  // the session camera is fixed; the mouse edits the photo's inputs
    handle_photo_input(s, r);
    return;
  }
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

namespace {
// The framebuffer the frame is drawn into (0: the window's; headless: an offscreen one).
GLuint bound_framebuffer() {
  GLint fbo = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &fbo);
  return static_cast<GLuint>(fbo);
}

struct PixelRect {
  int x, y, w, h;  // GL: y from the bottom of the framebuffer
};
PixelRect to_pixels(const Rect& r, float sx, float sy, int fb_height) {
  const int w = static_cast<int>(std::lround(r.w * sx));
  const int h = static_cast<int>(std::lround(r.h * sy));
  return {static_cast<int>(std::lround(r.x * sx)), fb_height - static_cast<int>(std::lround(r.y * sy)) - h, w, h};
}
}  // namespace

bool Viewport::unchanged(const AppState& s, const Rect& r, float sx, float sy, int fb_height) const {
  if (!s.save_view_path.empty() || !s.render_request.path.empty() || s.render.exchange.waiting()) return false;
  const PixelRect p = to_pixels(r, sx, sy, fb_height);
  if (p.w <= 0 || p.h <= 0) return drawn_w_ <= 0 || drawn_h_ <= 0;
  if (p.x != drawn_x_ || p.y != drawn_y_ || p.w != drawn_w_ || p.h != drawn_h_) return false;
  return frame_cache_.current(scene_, view_camera(s, p.w, p.h), p.w, p.h);
}

void Viewport::draw(AppState& s, const Rect& r, float sx, float sy, int fb_height) {
  const PixelRect p = to_pixels(r, sx, sy, fb_height);
  const int x = p.x, y = p.y, w = p.w, h = p.h;
  drawn_x_ = x, drawn_y_ = y, drawn_w_ = w, drawn_h_ = h;
  if (w <= 0 || h <= 0) return;
  frame_cache_.draw(scene_, view_camera(s, w, h), x, y, w, h);  // re-rendered only when something changed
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
    const GLuint frame_target = bound_framebuffer();
    guarded(s, "Rendering " + req.path, [&] {
      render::save_png(render_offscreen(s, req.width, req.height), req.path);
      log_info("rendered ", req.width, "x", req.height, " to ", req.path);
    });
    glBindFramebuffer(GL_FRAMEBUFFER, frame_target);
  }
  serve_render_frame(s);
}

void Viewport::serve_render_frame(AppState& s) {
  RenderFrameRequest req;
  if (!s.render.exchange.take(req)) return;
  const GLuint frame_target = bound_framebuffer();
  try {
    render::Scene& rs = render_scene_;
    if (s.body.get() != render_body_ && s.body) {
      render_body_ = s.body.get();
      rs.body.set_faces(s.body->faces());
      rs.body.set_parts(s.body->parts());
    }
    rs.body.set_geometry(req.body_vertices, req.body_normals);
    // The viewport's look: its colours, point size (scaled to the output height), background.
    const render::Scene& sc = scene_;
    rs.body.visible = s.view.show_body;
    rs.body.color = sc.body.color;
    rs.body.color_by_part = sc.body.color_by_part;
    rs.outfit.visible = !req.outfit.empty();
    if (!req.outfit.empty()) rs.outfit.set_points(req.outfit);
    rs.outfit.coloring = sc.outfit.coloring;
    rs.outfit.color = sc.outfit.color;
    rs.outfit.size_px = sc.outfit.size_px * std::max(1.0f, float(req.camera.height) / std::max(1, drawn_h_));
    rs.neural.visible = !req.neural.empty();
    if (!req.neural.empty()) {
      rs.neural.set_image(req.neural.width, req.neural.height, req.neural.data);
      rs.neural.camera = req.camera;
    }
    rs.background = sc.background;
    render::Framebuffer fb(req.camera.width, req.camera.height, 4);
    fb.bind();
    rs.draw(req.camera, 0, 0, req.camera.width, req.camera.height);
    const render::RgbaImage img = fb.read();
    glBindFramebuffer(GL_FRAMEBUFFER, frame_target);
    ImageU8 rgb;
    rgb.width = img.width;
    rgb.height = img.height;
    rgb.channels = 3;
    rgb.data.resize(size_t(img.width) * img.height * 3);
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
      for (int c = 0; c < 3; ++c) rgb.data[3 * i + c] = img.rgba[4 * i + c];
    s.render.exchange.answer(std::move(rgb));
  } catch (const std::exception& e) {
    glBindFramebuffer(GL_FRAMEBUFFER, frame_target);
    s.render.exchange.fail(e.what());
  }
}

render::RgbaImage Viewport::render_offscreen(AppState& s, int width, int height, int samples) {
  const GLuint frame_target = bound_framebuffer();
  render::Framebuffer fb(width, height, samples);
  fb.bind();
  scene_.draw(view_camera(s, width, height), 0, 0, width, height);
  render::RgbaImage img = fb.read();
  glBindFramebuffer(GL_FRAMEBUFFER, frame_target);
  return img;
}

}  // namespace pd::ui
