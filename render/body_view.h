// Puts a posed pd::Body into a Scene (mesh, drape points, skeleton overlay) and
// renders it offscreen: what `pointdrape render` and the GUI viewport share.
#pragma once
#include <string>
#include <vector>

#include "core/body/body.h"
#include "render/image.h"
#include "render/scene.h"

namespace pd::render {

// Part label of each of the body's 8192 drape points (label of the first
// vertex of its source pair); 8192 entries.
std::vector<int> drape_point_parts(const Body& body);

// Skeleton overlay of posed joints (24*3): joints as points, bones as lines.
void set_skeleton_overlay(OverlayLayer& overlay, const std::vector<float>& joints);

// SMPL joint names and parents (torch-free access to core/body's tables).
const char* joint_name(int joint);  // "pelvis", "l_hip", ...
int joint_parent(int joint);        // -1 for the root

// Axis-aligned bounds of a V*3 array.
void bounds(const std::vector<float>& xyz, glm::vec3& lo, glm::vec3& hi);

struct BodyRenderOptions {
  int width = 800, height = 800;
  float yaw_deg = 0.0f, pitch_deg = 5.0f;  // orbit angles around the body's centre
  bool show_body = true;
  bool show_points = false;      // the 8192 drape points
  bool show_skeleton = false;
  bool color_by_part = false;
  PointColoring point_coloring = PointColoring::Part;
  float point_size_px = 0.0f;    // 0: chosen from the image size
  int samples = 4;               // MSAA
  bool frame_with_mean_shape = true;  // frame the union with the mean shape (sizes stay comparable)
  glm::vec3 background{1.0f, 1.0f, 1.0f};
};

// Renders the body posed with `params` framed in the view (a GL context must be
// current; headless or not). Returns the image, rows top to bottom.
RgbaImage render_body(const Body& body, const BodyParams& params, const BodyRenderOptions& options,
                      Camera* camera_out = nullptr);

// `pointdrape render`: headless (EGL) render of a body file in a preset pose.
struct RenderBodyRequest {
  std::string body_path;            // "" = the default body
  std::string preset = "t-pose";
  std::vector<float> betas;         // up to the model's betas; the rest stay 0
  std::string out_path;             // PNG
  BodyRenderOptions options;
};
void render_body_png(const RenderBodyRequest& request);  // throws pd::Error

}  // namespace pd::render
