// Pose & Shape step logic (no ImGui): presets, per-joint slider angles <-> BodyParams::pose.
#include "ui/pose.h"

#include "core/util/error.h"
#include "ui/app_state.h"
#include "ui/pose_sliders.h"

namespace pd::ui {

void sync_euler_from_params(AppState& s) {
  for (int j = 0; j < 24; ++j) {
    auto e = axis_angle_to_euler_deg({s.params.pose[j * 3], s.params.pose[j * 3 + 1], s.params.pose[j * 3 + 2]});
    for (int k = 0; k < 3; ++k) s.pose_euler_deg[j * 3 + k] = e[k];
  }
}

void set_joint_euler(AppState& s, int joint, const std::array<float, 3>& euler_deg) {
  if (joint < 0 || joint >= 24) throw_error("pose", "joint index " + std::to_string(joint) + " out of range 0..23");
  const auto aa = euler_deg_to_axis_angle(euler_deg);
  for (int k = 0; k < 3; ++k) {
    s.pose_euler_deg[joint * 3 + k] = euler_deg[k];
    s.params.pose[joint * 3 + k] = aa[k];
  }
  s.pose_dirty = true;
}

void apply_preset(AppState& s, const std::string& name) {
  const BodyParams p = pose_preset(name);
  s.params.pose = p.pose;
  s.params.trans = p.trans;
  s.preset = name;
  sync_euler_from_params(s);
  s.pose_dirty = true;
}

void reset_pose(AppState& s) {
  s.params.pose.fill(0.0f);
  s.params.trans.fill(0.0f);
  s.preset = "t-pose";
  sync_euler_from_params(s);
  s.pose_dirty = true;
}

}  // namespace pd::ui
