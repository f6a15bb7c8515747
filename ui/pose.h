// The Pose & Shape step (ui/pose.cpp): the body's pose and shape are AppState::params (the
// canonical values) and AppState::pose_euler_deg (what the sliders show, ui/pose_sliders.h).
#pragma once
#include <array>
#include <chrono>
#include <string>

#include "core/body/pose_sequence.h"
#include "ui/timeline.h"

namespace pd::ui {

struct AppState;

// A pose sequence played on the body (Pose & Shape step, "Sequence"): each shown frame sets
// AppState::params like a preset does, so the body re-poses and the outfit re-drapes. The drape
// worker keeps only the latest request: when draping is slower than playback, the outfit shows
// the most recent frame it could drape and frames in between are skipped, never queued.
struct SequencePlayback {
  std::string path_field;   // what the path field shows
  std::string loaded_path;  // "" = no sequence
  PoseSequence sequence;
  PlaybackClock clock;
  bool use_shape = false;   // also apply each frame's betas (else the shape sliders' are kept)
  bool in_place = true;     // hold the first frame's horizontal (X, Z) position: the body stays in view
  int shown_frame = -1;     // the frame the body shows (-1: none since the load)
  bool play_when_ready = false;  // start playing once the body and the first frame's drape are shown
  std::string error;        // the last load's error ("" = none)
  std::chrono::steady_clock::time_point last_tick{};
  bool ticking = false;     // last_tick is set
};

void sync_euler_from_params(AppState& s);  // after params.pose changed (preset, load)
void set_joint_euler(AppState& s, int joint, const std::array<float, 3>& euler_deg);
// Applies a named preset (pd::pose_preset) to the pose; keeps betas.
void apply_preset(AppState& s, const std::string& name);
void reset_pose(AppState& s);

// Loads a pose sequence (pd::load_pose_sequence: .npz or .json) and shows its first frame,
// paused. On an error the sequence shown before is kept, the error is stored and rethrown.
void load_sequence(AppState& s, const std::string& path);
// Plays `sequence` (e.g. pd::pose_sequence_preset), named `label` in the panel; first frame, paused.
void set_sequence(AppState& s, PoseSequence sequence, const std::string& label);
void close_sequence(AppState& s);
// Shows frame `frame` (clamped) of the loaded sequence on the body.
void show_sequence_frame(AppState& s, int frame);
// Once per frame: advances the clock by the wall time since the last call (at most 0.25 s, so a
// stall does not jump ahead) and shows its frame when that changed.
void update_sequence(AppState& s);
bool sequence_playing(const AppState& s);

}  // namespace pd::ui
