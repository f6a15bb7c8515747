// SMPLify-style body fitting to 2D keypoints (FACTS, "Body fitting"): camera depth
// from the torso length, translation + global orientation on the torso, from each starting
// orientation of init_yaws_deg (the lowest final loss kept),
// then four stages over pose, shape and camera translation with a Geman-McClure
// robust reprojection term, bending, shape and pose (Gaussian mixture) priors, and an
// optional silhouette term from a person mask. Torch-free interface: GUI and CLI
// call it with plain types; it runs inside a pd::Job and publishes the current body.
//
// Frames: the body stays in its own world frame (body trans = 0, global orientation
// fitted); the camera looks at its front (Camera::front_view rotation) and its
// translation t is fitted. Keypoints and the camera live in the same image (usually
// the working crop).
#pragma once
#include <array>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/io/keypoints.h"
#include "core/util/job.h"

namespace pd {

struct Mask;

struct BodyFitOptions {
  double focal = 5000.0;                        // px of the working crop, > 0
  int crop_size = 512;                          // working crop side, px (the fit pipeline's crop)
  double crop_margin = 1.2;                     // crop side / person box side
  double rho = 100.0;                           // Geman-McClure scale, pixels
  std::vector<int> zero_weight_keypoints = {1, 8, 9, 12};  // OpenPose neck and hips (FACTS)
  double min_confidence = 0.05;                 // keypoints below are ignored
  std::array<double, 4> pose_prior_weights{404, 404, 57.4, 4.78};
  std::array<double, 4> shape_weights{100, 50, 10, 5};
  std::array<double, 4> bending_weights{32, 32, 8, 2};
  std::array<double, 4> silhouette_weights{0, 0.5, 1, 1};
  // Limbs through the torso (core/fit/limb_torso.h): torso_weights[s] * sum over the limb points of
  // (depth inside the torso's core / 1 cm)^2.
  std::array<double, 4> torso_weights{0, 10, 10, 10};
  std::array<int, 4> stage_iterations{30, 30, 40, 60};  // L-BFGS iterations per stage
  int camera_iterations = 40;
  double depth_weight = 100.0;                  // keeps t_z near its torso-length estimate in the camera stage
  // Starting orientations (degrees about the vertical; 180 = facing away from the camera): each
  // is fitted whole (camera stage + four stages), the lowest final loss is kept (1..8 angles).
  std::vector<double> init_yaws_deg{0, 180};
  int silhouette_vertices = 600;                // body vertices sampled for the silhouette term
  int pose_prior_components = 8, pose_prior_samples = 4000, pose_prior_em_iterations = 40;
  double pose_prior_jitter_rad = 0.12, pose_prior_covariance_reg = 1e-3;
  // Mocap pose file the prior trains on (`convert-mocap`; a relative path is looked up under
  // assets/); empty: the synthetic presets. pose_prior_samples / _jitter_rad apply to the latter.
  std::string pose_prior_mocap;
  double pose_prior_mocap_jitter_rad = 0.03, pose_prior_unmeasured_std_rad = 0.25;
  int pose_prior_mocap_mix_samples = 0;  // synthetic poses added to the captured ones
  uint64_t seed = 0;
};

// Reads assets/configs/fit_body.json (or `path`); missing keys keep their defaults,
// wrong types, a focal <= 0, a crop_size outside 64..4096 or a crop_margin outside 0.5..10
// are a pd::Error naming the key.
BodyFitOptions load_body_fit_options(const std::string& path = "");

// Snapshot published while fitting (for a live overlay).
struct BodyFitState {
  BodyParams params;
  Camera camera;
  int stage = 0;  // 0 camera, 1..4 the stages
  double loss = 0;
};

struct BodyFitResult {
  BodyParams params;
  Camera camera;
  double reproj_px = 0;   // mean reprojection error over the used keypoints, pixels of the fitted image
  std::array<double, kBody25Count> keypoint_error_px{};  // -1 where a keypoint was not used
  std::array<std::array<double, 2>, kBody25Count> projected{};  // fitted body's keypoints, pixels
  int used_keypoints = 0;
  double loss = 0;
  double seconds = 0;
  bool flipped = false;   // the start facing away (turned more than 90 degrees) won
  double limb_torso_m = 0;  // deepest limb point inside the torso's core (limb_torso.h), metres
};

// A fit that starts from a known body and camera (the previous frame of a tracked video)
// instead of the rest pose: no camera stage and no other starting orientation; the four stages run from `params`
// and `cam_t` (the camera translation in this fit's image; the rotation is always front_view),
// each stage with 0 iterations skipped. `fix_shape` holds the betas at params.betas.
// `temporal_weight` adds temporal_weight * |theta - start theta|^2 over the 72 pose angles
// (radians^2: global orientation and body pose), which keeps consecutive frames close.
struct BodyFitStart {
  BodyParams params;
  std::array<double, 3> cam_t{0, 0, 0};
  bool fix_shape = false;
  double temporal_weight = 0;
};

// What a BODY_25 keypoint corresponds to on the body: a joint (0..23) or a
// landmark vertex; -1 / -1 when the body has no counterpart (e.g. missing landmark).
struct KeypointTarget {
  int joint = -1;
  int vertex = -1;
};
std::array<KeypointTarget, kBody25Count> keypoint_targets(const Body& body);

// Projects the body keypoints of `params` through `camera` (pixels).
std::array<std::array<double, 2>, kBody25Count> project_body_keypoints(const Body& body, const BodyParams& params,
                                                                       const Camera& camera);

// Fits the body to `keypoints` (pixels of an image width x height). `person_mask`
// (same size, optional) adds the silhouette term. `ctx` / `snapshot` / `start` optional.
BodyFitResult fit_body(const Body& body, const PersonKeypoints& keypoints, int width, int height,
                       const BodyFitOptions& options, JobContext* ctx = nullptr,
                       Snapshot<BodyFitState>* snapshot = nullptr, const Mask* person_mask = nullptr,
                       const BodyFitStart* start = nullptr);

}  // namespace pd
