// The fit's preview image (see fit_overlay.h).
#include "core/fit/fit_overlay.h"

#include <algorithm>

#include "core/fit/soft_render.h"
#include "core/fit/visibility.h"

namespace pd {

ImageU8 render_fit_overlay(const Body& body, const BodyParams& params, const Camera& camera,
                           const std::vector<float>& points, const std::vector<uint8_t>& visible,
                           const ImageU8* background) {
  PosedBody posed = body.pose(params);
  std::vector<unsigned> faces = body.faces();
  SoftMesh mesh;
  mesh.vertices = &posed.vertices;
  mesh.faces = &faces;
  mesh.color = {0.55f, 0.75f, 1.0f};
  mesh.opacity = 0.55f;
  SoftPoints pts;
  pts.points = &points;
  pts.visible = visible;
  pts.radius_px = float(std::max(1.0, 1.2 * camera.width / 256.0));
  pts.depth_test = false;
  std::vector<SoftPoints> plist;
  if (!points.empty()) plist.push_back(pts);
  return soft_render(camera, {mesh}, plist, background, {90, 90, 90}).rgb;
}

ImageU8 render_fit_overlay(const Body& body, const BodyParams& params, const Camera& camera,
                           const std::vector<float>& points, const ImageU8* background) {
  std::vector<uint8_t> visible;
  if (!points.empty())
    visible = visible_points(points, rasterize_depth(body.pose(params).vertices, body.faces(), camera), camera, 2.5e-3);
  return render_fit_overlay(body, params, camera, points, visible, background);
}

}  // namespace pd
