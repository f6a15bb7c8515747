// Pose sequences (torch-free): a list of body parameters played at a frame rate. Read from
// SMPL-style .npz files as AMASS writes them and from the app's own JSON; written as JSON.
// Frames and units as in core/body/body.h (axis-angle radians in the parent frame, metres,
// world +Y up). Formats: docs/FORMATS.md, "Pose sequence".
#pragma once
#include <string>
#include <vector>

#include "core/body/body.h"

namespace pd {

struct PoseSequence {
  std::vector<pd::BodyParams> frames;
  double fps = 30;  // frames per second (finite, > 0)
};

// Largest sequence a loader accepts (about 14 minutes at 120 fps).
constexpr long kMaxPoseSequenceFrames = 100000;

// Reads a pose sequence, by content: a zip archive is an SMPL-style .npz (AMASS), anything
// else the app's JSON. pd::Error naming the file and the key on a missing key, a wrong shape,
// a NaN/inf value, no frames or more than kMaxPoseSequenceFrames.
//  .npz: `poses` (N,156) SMPL+H or (N,165) SMPL-X -> the first 66 values (joints 0-21) and zero
//        for SMPL's hand joints 22/23; (N,72) SMPL -> all 72; (N,66) -> 66 + zero hands. Or
//        `root_orient` (N,3) + `pose_body` (N,63) when there is no `poses`. `trans` (N,3)
//        (optional: zero), `betas` (K) or (1,K) (optional: zero; the first 10 kept),
//        `mocap_framerate` / `mocap_frame_rate` (optional: 30). float32 or float64.
//        AMASS's world is Z-up: its global orientation and translation are turned -90 degrees
//        about X into the app's Y-up world (a rigid turn of the whole motion about the origin).
//  .json: {"version": 1, "fps": 30, "betas": [<= 10], "frames": [{"pose": [72], "trans": [3]
//        (optional), "betas": [<= 10] (optional: the sequence's)}, ...]}
PoseSequence load_pose_sequence(const std::string& path);
// Writes the JSON form (atomic); per-frame "betas" only where they differ from the first
// frame's. pd::Error naming `path` for an empty or over-long sequence, a non-finite value or fps.
void save_pose_sequence(const std::string& path, const PoseSequence& sequence);
// The JSON text save_pose_sequence writes (floats written in their shortest exact form).
std::string pose_sequence_json(const PoseSequence& sequence);

// A looping sequence through named pose presets (pd::pose_preset): `frames` frames (>= 1)
// spread evenly over the transitions names[0] -> names[1] -> ... -> names[0], each joint
// rotation interpolated along the shortest arc (quaternion slerp), translation linearly.
PoseSequence pose_sequence_preset(const std::vector<std::string>& names, int frames, double fps = 30);
// Every `stride`-th frame (stride >= 1), at fps / stride.
PoseSequence subsample(const PoseSequence& sequence, int stride);

}  // namespace pd
