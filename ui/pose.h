// The Pose & Shape step (ui/pose.cpp): the body's pose and shape are AppState::params (the
// canonical values) and AppState::pose_euler_deg (what the sliders show, ui/pose_sliders.h).
#pragma once
#include <array>
#include <string>

namespace pd::ui {

struct AppState;

void sync_euler_from_params(AppState& s);  // after params.pose changed (preset, load)
void set_joint_euler(AppState& s, int joint, const std::array<float, 3>& euler_deg);
// Applies a named preset (pd::pose_preset) to the pose; keeps betas.
void apply_preset(AppState& s, const std::string& name);
void reset_pose(AppState& s);

}  // namespace pd::ui
