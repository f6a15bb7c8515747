// Pose sequences for the synthetic dataset: walk cycle, arm raises, squat,
// turn, leg lift, A <-> T, and random poses within joint limits. Angles follow
// SMPL (axis-angle in the parent frame; +Y up, body faces +Z, left = +X).
#pragma once
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace pd {

struct SequencePose {
  std::array<float, 72> pose{};  // radians
  bool standing = true;          // feet down, hips and knees nearly straight
};

const std::vector<std::string>& pose_sequence_names();  // walk, arm-raise, squat, turn, leg-lift, a-t, random

// `count` keyframes of the named sequence, jittered by the rng (amplitudes,
// phases). Throws pd::Error for an unknown name.
std::vector<SequencePose> make_pose_sequence(const std::string& name, int count, std::mt19937_64& rng);

// One random pose within the joint limits (degrees in pose_sequences.cpp).
SequencePose random_pose(std::mt19937_64& rng, double amount = 1.0);

}  // namespace pd
