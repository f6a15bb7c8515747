// Scene layers. Each keeps its data in managed GpuBuffers (set_* marks dirty,
// draw uploads when dirty) and draws with one shader program.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>

#include <array>
#include <memory>
#include <vector>

#include "render/camera.h"
#include "render/gpu_buffer.h"
#include "render/shader.h"

namespace pd::render {

// What a layer needs to draw: the camera (pd::Camera) for the viewport being drawn,
// and its GL matrices.
struct DrawContext {
  Camera camera;            // already fitted to the viewport size (pixels = the viewport's)
  glm::mat4 view{1.0f};     // view_matrix(camera)
  glm::mat4 proj{1.0f};     // projection_matrix(camera, near, far)
  float near_m = 0.05f, far_m = 100.0f;
  static DrawContext from_camera(const Camera& cam, float near_m = 0.05f, float far_m = 100.0f);
};

// Colours of body-part labels (pd::BodyPart order; 12 entries, the last ones spare).
const std::array<glm::vec3, 12>& part_palette();

// Shaded triangle mesh (the body).
class MeshLayer {
 public:
  // Bumped by every set_*: with the public fields it decides whether a cached frame is stale.
  uint64_t content_version() const { return version_; }
  // positions, normals: V*3; faces: F*3 vertex indices.
  void set_geometry(const std::vector<float>& positions, const std::vector<float>& normals);
  void set_faces(const std::vector<unsigned>& faces);
  void set_parts(const std::vector<int>& parts);  // V labels, for colour-by-part
  void draw(const DrawContext& dc);
  bool empty() const { return num_indices_ == 0 || num_vertices_ == 0; }
  size_t num_vertices() const { return num_vertices_; }

  bool visible = true;
  bool color_by_part = false;
  bool cull_back_faces = true;  // only applied to closed meshes (see orientation())
  glm::vec3 color{0.80f, 0.76f, 0.72f};
  GpuBuffer& position_buffer() { return positions_; }
  // +1: faces wind counter-clockwise seen from outside, -1: clockwise, 0: not closed / unknown
  // (from the signed volume, computed when the faces are set or first drawn).
  int orientation() const { return orientation_; }

 private:
  uint64_t version_ = 0;
  void update_orientation();
  GpuBuffer positions_, normals_, parts_, indices_{GL_ELEMENT_ARRAY_BUFFER};
  VertexArray vao_;
  std::unique_ptr<ShaderProgram> program_;
  size_t num_vertices_ = 0, num_indices_ = 0;
  std::vector<float> positions_copy_;   // for the orientation test only
  std::vector<unsigned> faces_copy_;
  int orientation_ = 0;
  bool orientation_stale_ = true;
};

// Signed volume of a triangle mesh (positions V*3, faces F*3): > 0 when the faces
// wind counter-clockwise seen from outside; surface area is returned in `area`.
double signed_volume(const std::vector<float>& positions, const std::vector<unsigned>& faces, double* area = nullptr);

// Area-weighted unit vertex normals of a triangle mesh (positions V*3, faces F*3); V*3.
std::vector<float> vertex_normals(const std::vector<float>& positions, const std::vector<unsigned>& faces);

enum class PointColoring : int { Uniform = 0, Index = 1, Part = 2 };

// Point cloud drawn as round screen-space splats of a fixed pixel size.
class PointLayer {
 public:
  // Bumped by every set_*: with the public fields it decides whether a cached frame is stale.
  uint64_t content_version() const { return version_; }
  void set_points(const std::vector<float>& xyz);  // N*3
  void set_parts(const std::vector<int>& parts);   // N labels (colour by part)
  void draw(const DrawContext& dc);
  size_t size() const { return count_; }

  bool visible = true;
  float size_px = 4.0f;
  bool shaded = true;  // sphere-like shading inside each splat
  float lift_m = 0.006f;  // drawn this much closer to the camera: points lying on the body stay visible
  PointColoring coloring = PointColoring::Index;
  glm::vec3 color{0.15f, 0.45f, 0.85f};
  GpuBuffer& position_buffer() { return positions_; }

 private:
  uint64_t version_ = 0;
  GpuBuffer positions_, parts_;
  VertexArray vao_;
  std::unique_ptr<ShaderProgram> program_;
  size_t count_ = 0, parts_count_ = 0;
};

// A photo seen through its pd::Camera: drawn behind everything, filling the
// image rectangle of the camera fitted to the viewport. Draw the 3D layers with
// the SAME camera (ImageLayer::camera fitted to the viewport) so they line up.
class ImageLayer {
 public:
  // Bumped by every set_*: with the public fields it decides whether a cached frame is stale.
  uint64_t content_version() const { return version_; }
  void set_image(int width, int height, std::vector<uint8_t> rgba);  // rows top to bottom
  bool empty() const { return texture_.empty(); }
  // Draws the image into the rectangle (x0, y0, x1, y1) (pixel edges, y down) of a viewport.
  void draw(const glm::vec4& image_rect, int viewport_w, int viewport_h);

  bool visible = true;
  float opacity = 1.0f;
  Camera camera;  // the camera the photo was taken with (width/height = image size)

 private:
  uint64_t version_ = 0;
  GpuTexture texture_;
  GpuBuffer quad_;
  VertexArray vao_;
  std::unique_ptr<ShaderProgram> program_;
};

// Overlay lines and points with per-vertex colours (joints, skeleton, keypoints), drawn on top.
class OverlayLayer {
 public:
  // Bumped by every set_*: with the public fields it decides whether a cached frame is stale.
  uint64_t content_version() const { return version_; }
  void set_points(const std::vector<float>& xyz, const std::vector<float>& rgb);  // N*3 each
  void set_lines(const std::vector<float>& xyz, const std::vector<float>& rgb);   // 2 vertices per line
  void draw(const DrawContext& dc);

  bool visible = true;
  bool on_top = true;  // ignore depth (always visible)
  float point_size_px = 8.0f;
  float line_width_px = 2.0f;

 private:
  uint64_t version_ = 0;
  GpuBuffer point_xyz_, point_rgb_, line_xyz_, line_rgb_;
  VertexArray point_vao_, line_vao_;
  std::unique_ptr<ShaderProgram> program_;
  size_t num_points_ = 0, num_line_vertices_ = 0;
};

}  // namespace pd::render
