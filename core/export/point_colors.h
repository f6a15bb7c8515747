// Colours of the exported outfit points (sRGB bytes, N*3).
//  * By class: one colour per outfit class (outfit_class_color); the class of a fitted code is
//    that of the nearest training code of the draping model (outfit_class_in_model).
//  * From a captured appearance (core/appearance): the appearance is neurally rendered on the
//    export pose from `views` cameras around the body (core/geom/camera.h orbit_view: yaw
//    360 k / views, the posed body's bounding box filling 85% of the image); point i takes the
//    mean of the rendered pixels at its projection over the views where it is visible (not behind
//    the body's depth + 2.5 mm, not behind another outfit point's disc by more than 1 cm, and
//    facing the camera: dot(normal, towards the camera) > 0.1), computed on the appearance's own
//    points (its code, draped on the pose); points correspond by index across codes (the draping
//    network's input points), so colour i goes to the exported point i. A point seen by no view
//    takes the colour of the nearest point that was seen.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/body/body.h"

namespace pd {

// sRGB colour of an outfit class (outfit_classes() in core/garment/templates.h); grey otherwise.
std::array<uint8_t, 3> outfit_class_color(const std::string& outfit_class);

// The class of the draping model's training outfit whose code is nearest to `code` (L2); "" when
// the model has no training codes (an untrained config) or no classes.
std::string outfit_class_in_model(const std::string& model_path, const std::vector<float>& code);

struct AppearanceColors {
  std::vector<uint8_t> rgb;       // N*3 per point
  std::vector<uint8_t> seen;      // N: 1 when a view saw the point
  std::vector<float> points;      // N*3 the appearance's own points on the pose
};

// See above. `drape_model` "" = the shipped draping model; `size` the rendered image side (px).
AppearanceColors appearance_point_colors(const std::string& appearance_path, const std::string& body_path,
                                         const std::string& drape_model, const BodyParams& params, int views = 4,
                                         int size = 256);

}  // namespace pd
