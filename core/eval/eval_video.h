// eval-video: body tracking and the video's outfit code scored on make-capture folders with
// the truth hidden from the fit. Each capture's turn (its "train" split) is laid out as a user's
// video would be - an image folder, a folder of cloth masks, a folder of OpenPose files named
// `<video>_<12-digit frame>_keypoints.json` - and fitted by run_video_fit (core/fit/video_fit.h),
// which sees nothing of truth.json. Then, against the truth:
//  * joint error: mean over frames and the 24 joints of |R (J - J_pelvis) - R' (J' - J'_pelvis)|
//    (each body's joints relative to its pelvis, in its own camera's axes), mm;
//  * jitter: mean over consecutive frames and joints of |(J_t - J_t-1) - (J'_t - J'_t-1)| in those
//    axes, mm (0 = the tracked motion moves exactly as the true one);
//  * the code's squared Chamfer (m^2, core/drape/losses.h) against the simulated garment's surface
//    points (truth.json "garment_points": held-out poses and frames of the turn), the code draped
//    on each of those frames' true body;
//  * seconds per frame of the tracking (both passes) and in all.
// With appearance_iterations (below), the appearance captured from the fitted session is scored
// on the capture's held-out frames (make-capture -> fit-video -> capture-appearance, truth hidden).
// With `baseline`, each frame is also fitted on its own (fit_body from scratch, the same crops):
// joint error and jitter of that for comparison.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pd {

class JobContext;

struct EvalVideoOptions {
  std::vector<std::string> captures;  // make-capture folders
  std::string work_dir;               // where the video layouts and sessions go
  int stride = 1;                     // every stride-th frame of the turn
  int max_frames = 0;                 // > 0: at most this many (the first ones)
  bool baseline = false;
  std::string model_path, video_config, outfit_config;  // "" = the shipped model, fit_video.json, fit_outfit.json
  // End to end (with appearance_iterations > 0): the fitted session captured (its capture folder
  // from the fits, GrabCut person masks; the capture's held-out frames added with bodies fitted on
  // their keypoints, the video's shape held) and scored on those held-out frames: SSIM and MS-SSIM
  // on the person crop; beside it, unless `appearance_truth` is off, the same capture trained on the
  // true bodies (truth.json) with the same iterations and seed.
  int appearance_iterations = 0;
  int appearance_frames = 0;          // > 0: at most this many fitted frames captured
  bool appearance_truth = true;
  std::string appearance_config;      // "" = assets/configs/capture_appearance.json
  uint64_t seed = 0;
};

// Lays out one capture's "train" split as a video (frames/, masks/, keypoints/ under `out`):
// what a user's video would be; nothing of truth.json is copied. Returns the number of frames.
int write_capture_as_video(const std::string& capture_dir, const std::string& out, int stride = 1, int max_frames = 0);

nlohmann::json eval_video(const EvalVideoOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
