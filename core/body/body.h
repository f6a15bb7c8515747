// Torch-free facade of the body model for render/, ui/ and app/: plain arrays
// in, plain arrays out. Frames and units as in core/body/body_model.h.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

namespace pd {

// SMPL's skeleton: 24 joints in SMPL's order (joint 0 = pelvis, the root).
constexpr int kNumJoints = 24;
extern const int kSmplParents[kNumJoints];      // -1 for the root
extern const char* const kSmplJointNames[kNumJoints];

struct BodyParams {
  std::array<float, 72> pose{};   // 24 axis-angle vectors, radians, parent frame
  std::array<float, 10> betas{};  // first 10 shape coefficients (extra ones zero)
  std::array<float, 3> trans{};   // metres
};

struct PosedBody {
  std::vector<float> vertices;  // V*3
  std::vector<float> normals;   // V*3, unit, area-weighted
  std::vector<float> joints;    // 24*3
};

struct BodyModel;

class Body {
 public:
  explicit Body(const std::string& path);  // throws pd::Error on bad files
  ~Body();
  Body(Body&&) noexcept;
  Body& operator=(Body&&) noexcept;

  int num_vertices() const;
  int num_betas() const;
  const std::vector<unsigned>& faces() const;  // F*3
  const std::vector<int>& parts() const;        // V part labels (BodyPart)
  const std::string& path() const;
  PosedBody pose(const BodyParams& params) const;  // no autograd, fast path
  // Draping-network input cloud of a posed body: 8192*3 floats.
  std::vector<float> drape_points(const PosedBody& posed) const;
  // Body part (BodyPart label) of each of those 8192 points: the part of the first vertex
  // of its pair; empty when the model has no draping input.
  std::vector<int> drape_point_parts() const;
  const BodyModel& model() const;  // torch-side model (include body_model.h to use)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The default body shipped in assets/body/ (asset_path("body/default.npz")).
std::string default_body_path();

// Named pose presets from assets/poses/presets.json ("t-pose", "a-pose", "walk", ...).
std::vector<std::string> pose_preset_names();
BodyParams pose_preset(const std::string& name);  // throws pd::Error for an unknown name
// A pose file: JSON {"pose": [72 axis-angle radians], "trans": [3] (optional), "betas": [<= 10]
// (optional)} - the layout of a capture's truth.json frame. pd::Error naming the file and field.
BodyParams load_pose_file(const std::string& path);

}  // namespace pd
