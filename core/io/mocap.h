// Motion capture in (torch-free): BVH files parsed and posed (forward kinematics), and their
// motion retargeted to the body model's 24 joints as SMPL-style axis-angle poses (the body's
// rest-pose frame: +Y up, facing +Z, T-pose). Behind `pointdrape convert-mocap`, whose pose
// file trains the body fit's pose prior (core/fit/pose_prior.h). Formats: docs/FORMATS.md,
// "Mocap poses".
//
// Retargeting aligns bone directions, it does not copy joint-local rotations: a BVH skeleton's
// rest pose (all channels zero) need not be a T-pose, and its joint frames need not match the
// body's (the Character Creator rig's bones all point along +Y at rest, CMU's original ASF
// skeleton has its legs splayed by 20 degrees), so per frame the world positions of the mapped
// joints are computed and every measured body joint gets the global rotation that takes its
// rest frame (bone direction + a second, twist-fixing direction) onto the same two directions
// in the capture. The second direction: for the pelvis and spine the left-right axis (hips,
// blended towards the shoulders up the spine), for the legs the knee/ankle hinge axis
// (foot x shin), for the arms the elbow hinge axis (upper arm x forearm where the elbow is bent,
// else the chest's frame carried along by the shortest swing). Joints the capture does not
// measure (collars, head, feet, hands) keep the identity local rotation: see
// kMocapUnmeasuredJoints.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace pd {

struct BvhJoint {
  std::string name;             // "End Site" points are named "<parent>_end"
  int parent = -1;
  std::array<double, 3> offset{};
  // Channel codes in file order: 0..2 X/Y/Z position, 3..5 X/Y/Z rotation (degrees).
  std::vector<int> channels;
  int first_channel = 0;        // index of its first channel in a frame's values
  bool end_site = false;
};

struct BvhMotion {
  std::vector<BvhJoint> joints;  // parents before children
  int num_channels = 0;
  int frames = 0;
  double frame_time = 0;         // seconds
  std::vector<float> values;     // frames * num_channels, as in the file
};

// Largest motion a loader accepts (channels x frames values).
constexpr long long kMaxBvhValues = 200LL * 1000 * 1000;

// Parses BVH text. pd::Error naming `where` for a malformed hierarchy (unknown keyword, braces,
// channel names, a joint without OFFSET), a frame count or frame time that is not positive and
// finite, fewer values than frames x channels, or a non-finite value.
BvhMotion parse_bvh(const std::string& text, const std::string& where);
BvhMotion load_bvh(const std::string& path);

// World positions (joints*3) and global rotations (joints x row-major 3x3) of every joint at
// `frame`: G_j = G_parent * R_j with R_j the product of its rotation channels in file order,
// p_j = p_parent + G_parent * (offset_j + position channels).
void bvh_pose(const BvhMotion& motion, int frame, std::vector<double>* positions,
              std::vector<std::array<double, 9>>* rotations = nullptr);

// Body joints the retargeting leaves at the identity local rotation (their motion is not in
// the capture's joint positions): collars 13/14, head 15, feet 10/11, hands 22/23.
extern const std::array<int, 7> kMocapUnmeasuredJoints;

struct MocapRetargetOptions {
  int stride = 10;       // every stride-th frame (>= 1)
  int first_frame = 0;   // skip frames before (some files start with a calibration pose)
};

struct MocapPoses {
  std::vector<std::array<float, 72>> poses;  // axis-angle, body-model frame (Y up)
  std::vector<std::array<float, 3>> trans;   // metres (capture scaled to the body's leg length)
  std::vector<int> clip;                     // index of the source motion of each pose
  double fps = 0;                            // of the subsampled frames (first clip's)
};

// The mapped capture joints: names tried in order, case-insensitive, any "prefix:" dropped
// (CMU's BVH, the Character Creator rig, Mixamo-style names). pd::Error naming `where` and the
// missing role ("left knee: none of LeftLeg, ...") when the skeleton lacks one.
// `rest_joints`: the body's 24 rest joint positions (metres, x y z).
MocapPoses retarget_bvh(const BvhMotion& motion, const std::array<double, 72>& rest_joints,
                        const MocapRetargetOptions& options, const std::string& where);

// Torso calibration: the capture's spine and the body's differ in shape (where the joints sit
// along it), which would give every pose a constant lower-back bend. From the standing frames of
// `raw` (both thighs and shins within 15 degrees of the world's down) the pelvis is re-based upright
// by its mean pitch there (C0 = Rx(theta), world up in the pelvis frame = Rx(theta) (0,1,0);
// G0' = G0 C0, L1/2' = C0^T L1/2), and by the mean
// local rotations M_j of spine1, spine2, spine3 and neck (M3 taken after C0) every pose's torso so
// that they become the identity: L3' = C0^T L3 C3, L6' = C3^T L6 C6, L9' = C6^T L9 C9, L12' = C9^T L12 C12,
// L16/17' = C9^T L16/17 with C3 = M3^T, C6 = M6^T C3, C9 = M9^T C6, C12 = M12^T C9 (limb world
// directions unchanged). Returns the number of standing frames used; with none, `poses` is left as
// it is. `convert_mocap` does this once per skeleton (files with the same joint names pooled).
int calibrate_torso(const MocapPoses& raw, MocapPoses* poses);

// Appends `b` to `a` (clip indices shifted past a's).
void append_mocap(MocapPoses& a, const MocapPoses& b);

class JobContext;
// `convert-mocap`: every input (a .bvh file, or a folder searched recursively for *.bvh, sorted
// by path) retargeted and appended; `sources` (optional) gets "path: frames -> poses" per clip.
// Progress per file on `ctx` (optional, cancellable). pd::Error when no .bvh file is found.
MocapPoses convert_mocap(const std::vector<std::string>& inputs, const std::array<double, 72>& rest_joints,
                         const MocapRetargetOptions& options, std::vector<std::string>* sources = nullptr,
                         JobContext* ctx = nullptr);

// The pose file: an AMASS-style .npz (`poses` (N,72) float32, `trans` (N,3), `mocap_framerate`,
// `clip` (N) int32), its world turned Z-up like AMASS's so `pointdrape pose-sequence --in` reads
// it back in the app's frame. Saving is atomic; loading checks keys, shapes and finiteness.
void save_mocap_poses(const std::string& path, const MocapPoses& poses);
MocapPoses load_mocap_poses(const std::string& path);

}  // namespace pd
