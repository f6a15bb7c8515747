#include "render/body_view.h"

#include <algorithm>
#include <limits>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"
#include "render/context.h"
#include "render/framebuffer.h"

namespace pd::render {

std::vector<int> drape_point_parts(const Body& body) { return body.drape_point_parts(); }

void set_skeleton_overlay(OverlayLayer& overlay, const std::vector<float>& joints) {
  const int n = static_cast<int>(joints.size() / 3);
  std::vector<float> pts(joints.begin(), joints.end()), pts_rgb, lines, lines_rgb;
  for (int j = 0; j < n; ++j) {
    // Left side (+X, odd SMPL joints from the hips down) red, right side blue, spine yellow.
    const std::string name = j < kNumJoints ? kSmplJointNames[j] : "";
    glm::vec3 c{0.95f, 0.85f, 0.25f};
    if (name.rfind("l_", 0) == 0 || name.rfind("left", 0) == 0) c = {0.95f, 0.30f, 0.25f};
    if (name.rfind("r_", 0) == 0 || name.rfind("right", 0) == 0) c = {0.25f, 0.50f, 0.95f};
    pts_rgb.insert(pts_rgb.end(), {c.r, c.g, c.b});
    const int parent = j < kNumJoints ? kSmplParents[j] : -1;
    if (parent >= 0 && parent < n) {
      for (int k = 0; k < 3; ++k) lines.push_back(joints[parent * 3 + k]);
      for (int k = 0; k < 3; ++k) lines.push_back(joints[j * 3 + k]);
      lines_rgb.insert(lines_rgb.end(), {c.r, c.g, c.b, c.r, c.g, c.b});
    }
  }
  overlay.set_points(pts, pts_rgb);
  overlay.set_lines(lines, lines_rgb);
}

const char* joint_name(int joint) {
  return joint >= 0 && joint < kNumJoints ? kSmplJointNames[joint] : "?";
}
int joint_parent(int joint) { return joint >= 0 && joint < kNumJoints ? kSmplParents[joint] : -1; }

void bounds(const std::vector<float>& xyz, glm::vec3& lo, glm::vec3& hi) {
  lo = glm::vec3(std::numeric_limits<float>::max());
  hi = glm::vec3(std::numeric_limits<float>::lowest());
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const glm::vec3 p{xyz[i], xyz[i + 1], xyz[i + 2]};
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  if (xyz.empty()) lo = hi = glm::vec3(0.0f);
}

RgbaImage render_body(const Body& body, const BodyParams& params, const BodyRenderOptions& o,
                      Camera* camera_out) {
  const PosedBody posed = body.pose(params);
  Scene scene;
  scene.background = o.background;
  scene.body.visible = o.show_body;
  scene.body.set_geometry(posed.vertices, posed.normals);
  scene.body.set_faces(body.faces());
  scene.body.set_parts(body.parts());
  scene.body.color_by_part = o.color_by_part;
  if (o.show_points) {
    scene.points.set_points(body.drape_points(posed));
    scene.points.set_parts(drape_point_parts(body));
    scene.points.coloring = o.point_coloring;
    scene.points.size_px = o.point_size_px > 0 ? o.point_size_px : std::max(2.0f, o.height / 220.0f);
  }
  scene.overlay.visible = o.show_skeleton;
  if (o.show_skeleton) set_skeleton_overlay(scene.overlay, posed.joints);

  OrbitCamera orbit;
  orbit.yaw_deg = o.yaw_deg;
  orbit.pitch_deg = o.pitch_deg;
  glm::vec3 lo, hi;
  bounds(posed.vertices, lo, hi);
  if (o.frame_with_mean_shape) {
    // Frame the union with the mean shape in the same pose, so renders of different
    // shapes show their size relative to the mean instead of all filling the image.
    BodyParams mean = params;
    mean.betas.fill(0.0f);
    glm::vec3 mlo, mhi;
    bounds(body.pose(mean).vertices, mlo, mhi);
    lo = glm::min(lo, mlo);
    hi = glm::max(hi, mhi);
  }
  orbit.frame(lo, hi, static_cast<float>(o.width) / o.height, 1.08f);
  const Camera cam = orbit.pinhole(o.width, o.height);
  if (camera_out) *camera_out = cam;

  Framebuffer fb(o.width, o.height, o.samples);
  fb.bind();
  scene.draw(cam, 0, 0, o.width, o.height);
  check_gl("render_body");
  return fb.read();
}

void render_body_png(const RenderBodyRequest& r) {
  if (r.out_path.empty()) throw_error("render", "no output file given (--out FILE.png)");
  const std::string path = r.body_path.empty() ? default_body_path() : r.body_path;
  const Body body(path);
  BodyParams params = pose_preset(r.preset);
  if (static_cast<int>(r.betas.size()) > std::min(body.num_betas(), 10))
    throw_error("render: --betas", "got " + std::to_string(r.betas.size()) + " values, the body has " +
                                       std::to_string(std::min(body.num_betas(), 10)) + " betas");
  for (size_t i = 0; i < r.betas.size(); ++i) params.betas[i] = r.betas[i];
  auto ctx = create_headless_context();
  log_debug("render: ", ctx->renderer());
  const RgbaImage img = render_body(body, params, r.options);
  save_png(img, r.out_path);
  log_info("wrote ", r.out_path, " (", img.width, "x", img.height, ", preset ", r.preset, ")");
}

}  // namespace pd::render
