// The pose sliders' maths: a joint's axis-angle rotation <-> the XYZ Euler angles the sliders
// show. Euler XYZ in degrees, R = Rx(a) Ry(b) Rz(c), in the joint's parent frame; axis-angle in
// radians (direction = axis, length = angle), as BodyParams::pose stores it.
#pragma once
#include <array>

namespace pd::ui {

std::array<float, 3> axis_angle_to_euler_deg(const std::array<float, 3>& aa);
std::array<float, 3> euler_deg_to_axis_angle(const std::array<float, 3>& euler);

}  // namespace pd::ui
