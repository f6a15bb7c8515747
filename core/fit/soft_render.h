// Small CPU renderer for previews, overlays and the synthetic sample photo:
// z-buffered triangles with per-vertex colours, Lambert + ambient lighting,
// and points drawn as depth-tested discs (core/geom/raster.h). Camera convention of
// core/geom/camera.h.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/geom/camera.h"
#include "core/io/image.h"

namespace pd {

struct SoftMesh {
  const std::vector<float>* vertices = nullptr;  // V*3 world
  const std::vector<unsigned>* faces = nullptr;  // F*3
  std::vector<float> colors;                     // V*3 in [0,1]; empty -> `color`
  std::array<float, 3> color{0.7f, 0.7f, 0.7f};
  float opacity = 1.0f;  // < 1 blends over what is behind (no sorting: draw it last)
  bool two_sided = true;
  // Optional per-pixel colour: `attributes` (V*attribute_dim floats, e.g. rest-pose
  // coordinates) interpolated perspective-correctly at each pixel and handed to
  // `texture`, whose RGB in [0,1] replaces colors/color.
  const std::vector<float>* attributes = nullptr;
  int attribute_dim = 0;
  std::function<std::array<float, 3>(const float* attributes)> texture;
  // Optional V values in [0,1]: the share of the directional light reaching each vertex
  // (shadows), interpolated per pixel; it scales the diffuse term only. Empty: all lit.
  std::vector<float> light_visibility;
};

struct SoftPoints {
  const std::vector<float>* points = nullptr;  // N*3 world
  std::vector<uint8_t> visible;                // N, empty = all
  std::array<float, 3> color{1.0f, 0.55f, 0.1f};
  std::vector<float> colors;                   // N*3, optional
  float radius_px = 1.5f;
  bool depth_test = true;
};

struct SoftLight {
  std::array<float, 3> direction{0.3f, 0.4f, 1.0f};  // direction the light travels, camera frame (+z: from the camera)
  float ambient = 0.35f, diffuse = 0.75f;
};

struct SoftFrame {
  ImageU8 rgb;                // 3 channels, camera size
  std::vector<float> depth;   // camera z, +inf where empty
  std::vector<int16_t> id;    // per pixel: index of the front mesh (-1 none), points: 1000 + list index
};

// `background` (optional) must have the camera's size (1 or 3 channels); otherwise the
// frame starts from `clear` colour.
SoftFrame soft_render(const Camera& camera, const std::vector<SoftMesh>& meshes, const std::vector<SoftPoints>& points,
                      const ImageU8* background = nullptr, std::array<uint8_t, 3> clear = {0, 0, 0},
                      const SoftLight& light = {});

}  // namespace pd
