// Body tracking through a video and one outfit code for it (`pointdrape fit-video`, the GUI's
// video input). Torch-free interface.
//
//   frames (core/io/image_sequence.h: a video file or an image folder, a range and stride)
//   + cloth masks (a folder matched by frame number; optionally propagated by GrabCut from the
//     frames that have one) + OpenPose keypoints (a folder of per-frame files)
//   -> pass 1: the first frame fitted from scratch (fit_body), every next one started from the
//      previous frame's pose and camera with a temporal term (BodyFitStart), shape free; a frame
//      whose tracked fit is poor is also fitted from scratch and the better kept (re-acquired);
//   -> one shape for the video: the per-coefficient median of pass 1's betas;
//   -> pass 2: the same tracking with the shape held;
//   -> the outfit code fitted jointly on several frames' cloth masks (fit_outfit_code_views);
//   -> a FitSession of one reference frame (so everything that reads a session works) whose
//      `video` holds every frame's fit (video.json in the session folder).
// Frames without keypoints, or without a mask (and no propagation), are skipped with a message;
// too few left (options.min_frames) is an error. Settings: assets/configs/fit_video.json.
#pragma once
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/fit/fit_pipeline.h"
#include "core/io/image_sequence.h"

namespace pd {

struct VideoFitRequest {
  std::string video;              // video file or image folder
  FrameRange range;
  std::string masks;              // folder of cloth masks, matched by frame number ("" = none)
  bool propagate_masks = false;   // frames without a mask get one propagated from the nearest that has one
  MaskOptions mask_options;
  std::string keypoints;          // folder of OpenPose per-frame files
  std::string keypoints_name;     // the video's name in it, when it holds several
  int person = -1;                // the first frame's person (-1: the largest); later frames: the one tracked
  std::string body_path, model_path, body_config, outfit_config, video_config;  // "" = defaults
  bool fit_outfit = true;
};

struct VideoFitOptions {
  int min_frames = 3;                                  // fewer usable frames is an error
  double temporal_weight = 2000.0;                     // BodyFitStart::temporal_weight
  std::array<int, 4> track_stage_iterations{0, 0, 10, 15};  // the tracked frames' stages
  double reacquire_px = 12.0;                          // tracked fit worse than this (crop px): also fit from scratch
  int code_frames = 6;                                 // frames the outfit code is fitted on
  int code_seed_views = 1, code_joint_iterations = 40;
  int max_propagation_gap = 60;                        // frames a mask is propagated at most
};
// Reads assets/configs/fit_video.json (or `path`); missing keys keep their defaults; wrong
// types or values out of range are a pd::Error naming the key.
VideoFitOptions load_video_fit_options(const std::string& path = "");

// One frame of the video.
struct VideoFrameFit {
  int position = 0, number = 0;  // in the sequence; the frame number (image_sequence.h)
  std::string name;
  bool fitted = false;
  std::string skipped;           // why not, when not fitted
  bool mask_propagated = false;
  bool reacquired = false;       // fitted from scratch again because tracking was lost
  CropTransform crop;            // original px -> crop px
  Camera camera;                 // crop frame
  Camera camera_original;        // the same camera in original pixels
  BodyParams body;               // the video's shape, this frame's pose
  PersonKeypoints keypoints;     // the person used, original pixels
  double reproj_px = 0;          // mean keypoint error, original pixels
  double reproj_px_crop = 0;
  double seconds = 0;            // both passes
};

struct VideoFit {
  std::string video;             // absolute path
  std::string masks, keypoints;  // the folders (absolute; "" = none)
  int image_width = 0, image_height = 0, crop_size = 0;
  std::vector<VideoFrameFit> frames;  // every selected frame, fitted or skipped, in order
  std::array<float, 10> betas{};
  std::vector<float> code;
  std::vector<int> code_frames;  // indices into frames
  double code_mask_iou = 0;      // mean over the code frames
  int reference = -1;            // index into frames: the frame the session shows
  double seconds_body = 0, seconds_outfit = 0, seconds = 0;
  int fitted_count() const;
};

nlohmann::json video_fit_to_json(const VideoFit& v);
// pd::Error naming `where` and the field when malformed.
VideoFit video_fit_from_json(const nlohmann::json& j, const std::string& where);

// Tracks the body and fits the code; the returned session's `video` is video_fit_to_json.
// Progress over both passes and the code fit; cancel through ctx. The snapshots show the
// frame being fitted (its crop frame) and the outfit fit.
FitSession run_video_fit(const VideoFitRequest& request, JobContext* ctx = nullptr,
                         Snapshot<BodyFitState>* body_snapshot = nullptr,
                         Snapshot<OutfitFitState>* outfit_snapshot = nullptr);

// The cloth mask of a frame propagated from a neighbouring frame's `from` (same size): shifted by
// the person's keypoint-box motion (`kp_from` -> `kp_to`), then GrabCut on `image` seeded by it in
// a region around it; the shifted mask itself when GrabCut keeps under a quarter of it.
Mask propagate_cloth_mask(const Mask& from, const PersonKeypoints& kp_from, const PersonKeypoints& kp_to,
                          const ImageU8& image);

// The start of a tracked frame: `prev` (a fit in crop `prev_crop`, its camera translation
// `prev_t`) moved into crop `next_crop` so that the body's weak-perspective image in the
// original pixels stays where it was (`camera` gives the focal and principal point of the
// crop frame). Exposed for the tests.
std::array<double, 3> camera_t_for_crop(const std::array<double, 3>& prev_t, const CropTransform& prev_crop,
                                        const CropTransform& next_crop, const Camera& camera);

}  // namespace pd
