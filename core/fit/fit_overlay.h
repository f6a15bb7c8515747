// The fit's preview image: the fitted body (translucent) and the visible outfit points.
#pragma once
#include <cstdint>
#include <vector>

#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/io/image_io.h"

namespace pd {

// Over `background` (must match camera size; nullptr = grey).
ImageU8 render_fit_overlay(const Body& body, const BodyParams& params, const Camera& camera,
                           const std::vector<float>& points, const std::vector<uint8_t>& visible,
                           const ImageU8* background);
// The same with the points' visibility computed at `camera`: those the posed body does not hide
// (2.5 mm tolerance), as the fit and video-fit previews show them.
ImageU8 render_fit_overlay(const Body& body, const BodyParams& params, const Camera& camera,
                           const std::vector<float>& points, const ImageU8* background);

}  // namespace pd
