// Differentiable point rasteriser of the neural appearance (CPU custom autograd op).
// Each point carries p descriptor channels; it is drawn as a disc of `radius_px` pixels
// (core/geom/raster.h raster_point) with an opacity that falls off towards the rim. Per
// pixel the nearest `max_per_pixel` points (by camera depth) are composited front to
// back: F = sum_k T_k a_k f_k, T_k = prod_{j<k} (1 - a_j); coverage = 1 - prod_k (1 - a_k).
// Points hidden by the body (camera depth > body depth at the pixel + occlusion_eps)
// are dropped. Gradients flow to the descriptors only (positions are data).
// Opacity at a pixel centre d pixels from the point: a = opacity * (1 - d^2 / radius_px^2).
// Frames: world points through a pd::Camera (core/geom/camera.h).
#pragma once
#include <vector>

#include <torch/torch.h>

#include "core/geom/camera.h"
#include "core/geom/raster.h"

namespace pd {

struct PointRasterSettings {
  double radius_px = 1.5;     // disc radius in pixels (FACTS: 1.5)
  int max_per_pixel = 8;      // K nearest points composited per pixel (FACTS: 8)
  double opacity = 0.9;       // a at the disc centre
  double occlusion_eps = 0.015;  // metres behind the body surface a point may lie and still show
};

struct PointRaster {
  torch::Tensor features;  // (H,W,p) composited descriptors, float32, channels-last
  torch::Tensor coverage;  // (H,W,1) 1 - prod(1 - a)
};

// points: N*3 world floats (no gradient); descriptors: (N,p) float32 (gradient flows
// here); body_depth: the body's camera-depth buffer at the camera's size (nullptr: no
// occlusion). Throws pd::Error when sizes disagree.
PointRaster rasterize_points(const Camera& camera, const std::vector<float>& points, const torch::Tensor& descriptors,
                             const DepthBuffer* body_depth, const PointRasterSettings& settings = {});

// The body layer: per pixel the front body triangle (vertex ids, perspective-correct
// weights) and the body's depth buffer, from the CPU rasteriser.
struct BodyRaster {
  int width = 0, height = 0;
  DepthBuffer depth;             // camera z of the front body surface (+inf where none)
  std::vector<int64_t> ids;      // H*W*3 vertex ids (0 where no body; see `covered`)
  std::vector<float> weights;    // H*W*3 attribute weights (0 where no body)
  std::vector<uint8_t> covered;  // H*W 1 where the body is drawn
};
BodyRaster raster_body(const Camera& camera, const std::vector<float>& vertices, const std::vector<unsigned>& faces);

// Vertex descriptors (V,p) interpolated over the body raster: features (H,W,p) (zero where
// no body) and coverage (H,W,1) (1 where the body is drawn). Differentiable in the descriptors.
PointRaster body_descriptor_image(const BodyRaster& body, const torch::Tensor& vertex_descriptors);

// The renderer's input (H,W,p+2) channels-last: the points composited over the body layer
// (F_points + (1 - coverage_points) * F_body), the points' coverage, the body's coverage.
// `points` may be undefined (features empty): the body-only baseline.
torch::Tensor renderer_input(const PointRaster& points, const PointRaster& body);

}  // namespace pd
