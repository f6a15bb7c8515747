// The capture trainer (capture-appearance): fits per-point descriptors, per-body-vertex
// descriptors and the neural renderer to the frames of one capture, or the renderer
// alone across many captures (the shipped renderer prior). Per capture: the body of each
// frame (truth.json, or the body fit on the frame's keypoints), one outfit code fitted
// jointly on several frames' cloth masks, the outfit points draped by the network per
// frame. Loss: L1 + MS-SSIM on RGB composited over a random background colour, -log Dice
// on the person and cloth masks; random affine augmentation (applied to the camera for
// the rasteriser and to the target frame alike); Adam (FACTS "Appearance").
// Settings: assets/configs/capture_appearance.json.
#pragma once
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/appearance/appearance_file.h"
#include "core/appearance/capture.h"
#include "core/appearance/neural_render.h"
#include "core/util/job.h"

namespace pd {

class JobContext;

// What the trainer shows while it runs (the GUI's Appearance step): the first frame of the
// latest batch as rendered and as its target (augmented alike, over the batch's background).
struct CapturePreview {
  int iteration = 0, iterations = 0;
  double loss = 0;           // the batch's loss
  double ssim = 0;           // SSIM of the shown render against its target
  double heldout_ssim = -1;  // the latest held-out SSIM (-1: none yet, or no held-out frames)
  ImageU8 render, target;    // RGB
};

struct CaptureTrainConfig {
  int size = 256;              // training frame width (frames resized)
  int iterations = 3000;       // renderer + descriptor steps
  int batch = 2;
  int descriptor_dim = 16;
  double lr_renderer = 1e-4, lr_descriptors = 1e-2, beta1 = 0.5, beta2 = 0.999;
  double w_l1 = 1.0, w_ms_ssim = 1.0, w_dice = 1.0;
  // Binary cross-entropy on the person and cloth masks beside -log Dice: Dice's gradient on a
  // background pixel is tiny, so without it the mask settles at a few percent over the whole
  // background (a grey veil once composited); cross-entropy drives it to 0.
  double w_mask_bce = 1.0;
  double aug_rotate_deg = 20, aug_translate = 0.15, aug_scale_min = 0.8, aug_scale_max = 1.2;
  bool random_background = true;
  int eval_every = 250;        // held-out SSIM in the log
  int eval_frames = 8;         // held-out frames scored each time (evenly spaced)
  // Descriptors no training frame gave a gradient to (points and body vertices never seen, e.g.
  // the back of a one-photo capture) take the mean of this many nearest seen ones.
  int fill_neighbours = 8;
  int checkpoint_every = 500;
  int code_views = 6;          // training frames of the joint outfit-code fit
  int code_seed_views = 2;     // of which this many get a single-view fit first
  int code_joint_iterations = 100;
  int code_coarse_iterations = -1, code_refine_iterations = -1;  // >= 0 override fit_outfit.json
  PointRasterSettings raster;
  nlohmann::json json;
};
CaptureTrainConfig load_capture_train_config(const std::string& path = "");  // "" = assets/configs/capture_appearance.json

struct CaptureTrainOptions {
  std::vector<std::string> captures;  // one capture, or many for the renderer prior
  std::string out;                    // appearance file (one capture) or renderer file (prior)
  std::string body_mode = "truth";    // truth | fit | fitted (a capture made from a fit session)
  // A fit session to capture instead of `captures`: its capture folder (session_capture.h) is
  // written to `session_capture` ("" = <out>.capture) and trained with body mode "fitted".
  std::string session, session_capture, person_masks;
  int session_frames = 0;             // > 0: at most this many of a video session's frames
  std::string init;                   // renderer to start from; "" = the shipped prior when present
  bool no_init = false;               // a fresh renderer from `renderer_config`
  std::string renderer_config;        // "" = assets/configs/renderer_fast.json
  std::string config;                 // "" = assets/configs/capture_appearance.json
  std::string body_path, drape_model;
  bool baseline = false;              // body descriptors only (no outfit points)
  bool prior = false;                 // train the renderer across `captures`, write a renderer file
  int iterations = 0;                 // > 0 overrides the config
  double max_minutes = 0;             // > 0: stop (and save) after this wall time
  int size = 0;                       // > 0 overrides the config's frame width
  uint64_t seed = 0;
  bool resume = false;                // continue from <out>.ckpt
  std::string command;                // for the file's training summary
  Snapshot<CapturePreview>* preview = nullptr;  // published every `preview_every` iterations
  int preview_every = 10;
};

// Indices of the frames of `c` whose split is one of `splits`, in frame order.
std::vector<size_t> split_frames(const Capture& c, const std::vector<std::string>& splits);

// A capture prepared for the renderer: frames (resized), per-frame scene and body,
// and the outfit code.
struct PreparedCapture {
  Capture capture;
  std::vector<NeuralScene> scenes;  // per frame
  std::vector<BodyParams> bodies;   // per frame
  std::vector<float> code;
  double code_mask_iou = 0;
};
PreparedCapture prepare_capture(const std::string& dir, const Body& body, const OutfitModel& drape,
                                const std::string& body_mode, const CaptureTrainConfig& config, bool points,
                                uint64_t seed, JobContext* ctx = nullptr, const std::vector<std::string>& splits = {});

// Scores of rendered frames against the truth, on the person crop (metrics.h person_crop of
// the true and rendered person masks), both composited over white.
struct FrameScores {
  double ssim = 0, ms_ssim = 0, psnr = 0;
  int frames = 0;
};
FrameScores score_frames(const Appearance& appearance, const Body& body, const PreparedCapture& capture,
                         const std::vector<size_t>& frames);
// Flicker: mean |frame_t - frame_{t-1}| of our renders inside the person crop (the union of
// all frames' crops) over the same for the true frames; `frames` consecutive.
double flicker_ratio(const Appearance& appearance, const Body& body, const PreparedCapture& capture,
                     const std::vector<size_t>& frames);

struct CaptureTrainResult {
  Appearance appearance;  // the (last) capture's, with the trained renderer
  nlohmann::json log;     // per eval: iteration, seconds, loss, heldout ssim / ms_ssim
  PreparedCapture prepared;  // the (last) capture's frames, bodies and scenes
  std::vector<double> loss_curve;  // per iteration of this run
};
CaptureTrainResult capture_appearance(const CaptureTrainOptions& options, JobContext* ctx = nullptr);

// Descriptor rows (N, D) not `seen` (N, bool) set to the mean of the `k` nearest seen rows by
// `positions` (N*3, e.g. the points in a training frame). Returns the rows filled (0 when none
// or none seen).
int fill_unseen_descriptors(torch::Tensor& descriptors, const std::vector<float>& positions, const torch::Tensor& seen,
                            int k);

}  // namespace pd
