// Pose & Shape step logic (no ImGui): presets, per-joint slider angles <-> BodyParams::pose.
#include "ui/pose.h"

#include <algorithm>

#include "core/util/error.h"
#include "core/util/log.h"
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

void set_sequence(AppState& s, PoseSequence sequence, const std::string& label) {
  if (sequence.frames.empty()) throw_error(label, "no frames");
  SequencePlayback& q = s.sequence;
  q.sequence = std::move(sequence);
  q.error.clear();
  q.loaded_path = label;
  q.clock.pause();
  q.clock.set_length(static_cast<int>(q.sequence.frames.size()), q.sequence.fps);
  q.clock.seek(0);
  q.ticking = false;
  q.shown_frame = -1;
  show_sequence_frame(s, 0);
  log_info("pose sequence ", label, ": ", q.sequence.frames.size(), " frames at ", q.sequence.fps, " fps");
}

void load_sequence(AppState& s, const std::string& path) {
  s.sequence.path_field = path;
  PoseSequence seq;
  try {
    seq = load_pose_sequence(path);
  } catch (const std::exception& e) {
    s.sequence.error = e.what();
    throw;
  }
  set_sequence(s, std::move(seq), path);
}

void close_sequence(AppState& s) {
  SequencePlayback& q = s.sequence;
  q.clock.pause();
  q.sequence = PoseSequence{};
  q.clock.set_length(0, 30.0);
  q.loaded_path.clear();
  q.shown_frame = -1;
}

void show_sequence_frame(AppState& s, int frame) {
  SequencePlayback& q = s.sequence;
  const auto& frames = q.sequence.frames;
  if (frames.empty()) throw_error("pose sequence", "none loaded");
  frame = std::clamp(frame, 0, static_cast<int>(frames.size()) - 1);
  const BodyParams& p = frames[frame];
  s.params.pose = p.pose;
  s.params.trans = p.trans;
  if (q.in_place) s.params.trans = {0.0f, p.trans[1] - frames[0].trans[1], 0.0f};
  if (q.use_shape) s.params.betas = p.betas;
  s.preset = "";
  sync_euler_from_params(s);
  s.pose_dirty = true;
  q.shown_frame = frame;
}

void update_sequence(AppState& s) {
  SequencePlayback& q = s.sequence;
  const auto now = std::chrono::steady_clock::now();
  const double dt = q.ticking ? std::chrono::duration<double>(now - q.last_tick).count() : 0.0;
  q.last_tick = now;
  q.ticking = q.clock.playing();
  if (q.sequence.frames.empty()) return;
  if (q.play_when_ready && s.body && !s.pose_dirty && !s.outfit.model_key.empty() && outfit_settled(s)) {
    q.play_when_ready = false;
    q.clock.play();
  }
  q.clock.advance(std::min(dt, 0.25));
  if (q.clock.frame() != q.shown_frame) show_sequence_frame(s, q.clock.frame());
}

bool sequence_playing(const AppState& s) { return s.sequence.clock.playing() && !s.sequence.sequence.frames.empty(); }

}  // namespace pd::ui
