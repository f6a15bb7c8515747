// Body-depth visibility of points (FACTS, "Outfit code fitting"): the posed body
// mesh is rasterised on the CPU (core/geom/raster.h) into a depth map (camera z, metres) through the
// fitted camera; a point is visible when no body covers its pixel, or when its depth
// is at most body depth + tolerance (in front of, or on, the body). Hard mask.
#pragma once
#include <cstdint>
#include <vector>

#include "core/geom/camera.h"
#include "core/geom/raster.h"

namespace pd {

// height*width camera z (metres); +inf where no triangle covers the pixel.
using DepthMap = DepthBuffer;

// Z-buffer of triangles `faces` (F*3 vertex ids) over `vertices` (V*3, world frame),
// sampled at pixel centres (integer coordinates), size = camera.width x camera.height.
// Triangles behind the camera (any vertex with z <= near) are skipped.
DepthMap rasterize_depth(const std::vector<float>& vertices, const std::vector<unsigned>& faces, const Camera& camera,
                         double near = 1e-3);

// Per point (N*3 world): 1 when visible (see above), 0 when hidden by the body or
// behind the camera. Points outside the image count as visible (no body there).
std::vector<uint8_t> visible_points(const std::vector<float>& points, const DepthMap& depth, const Camera& camera,
                                    double tolerance = 2.5e-3);

}  // namespace pd
