// The single-image fitting pipeline (torch-free facade for the CLI and the GUI):
//   image + cloth mask + OpenPose keypoints -> working crop (FACTS: square box around
//   the person x1.2, 512 px for the body fit, 256 px for the outfit fit) -> body fit ->
//   body depth map -> outfit-code fit -> FitSession (saved by core/fit/fit_session.h).
// The inputs are taken in memory (FitInputs): the CLI loads the files a FitRequest names,
// the GUI passes the photo, mask and keypoints it holds.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/fit/body_fit.h"
#include "core/geom/camera.h"
#include "core/fit/outfit_fit.h"
#include "core/io/image_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/io/session_io.h"
#include "core/util/job.h"

namespace pd {

struct FitRequest {
  std::string image;        // PNG/JPEG, or a video (then `frame` picks the frame)
  int frame = 0;
  std::string mask;         // cloth mask (any MaskFormat)
  MaskOptions mask_options;
  std::string keypoints;    // OpenPose JSON
  int person = -1;          // -1: the largest person
  std::string person_mask;  // optional person silhouette (body-fit silhouette term)
  std::string body_path;    // "" = default body
  std::string model_path;   // "" = default draping model (see load_outfit_model)
  std::string body_config, outfit_config;  // "" = assets/configs/fit_body.json / fit_outfit.json
  int crop_size = 0;        // body-fit crop, px (0 = the body-fit config's crop_size)
  double crop_margin = 0;   // person box -> crop side (0 = the body-fit config's crop_margin)
  bool fit_outfit = true;
};

// The image, cloth mask, keypoints and person silhouette of one fit, in memory, each with
// where it came from. An input whose source is not given() is loaded by load_fit_inputs.
struct FitInputs {
  ImageU8 image;              // RGB; the photo, or the video frame FitRequest::frame
  InputSource image_source;
  Mask mask;                  // binary cloth mask, image size (empty: none)
  InputSource mask_source;
  PersonKeypoints keypoints;  // the person to fit, image pixels
  InputSource keypoints_source;
  Mask person_mask;           // binary person silhouette, image size (empty: none; a file only)
  InputSource person_mask_source;
};

// Loads each input `given` does not hold (its source not given()) from the file `request`
// names, with the request's frame, mask options and person. pd::Error naming what is missing.
FitInputs load_fit_inputs(const FitRequest& request, FitInputs given = {});

// Photos whose longest side is above kMaxFitImageSide px are fitted downscaled to it: the photo,
// the masks and the keypoints together (run_fit logs the sizes); the session stays in the
// photo's own pixels (its crop and camera_original map the original photo). The decoder's hard
// limit (core/io/image.h, 100 megapixels) refuses larger files before any allocation.
constexpr int kMaxFitImageSide = 4096;
// The inputs resampled to new_width x new_height: the photo by area averaging, the masks by area
// and a threshold at half (resize_mask), the keypoints so that each keeps its place on the photo
// (pixel centres: x' = (x + 0.5) * new_width / width - 0.5; y likewise).
FitInputs resize_fit_inputs(const FitInputs& in, int new_width, int new_height);

// The smallest photo a person is fitted in, and the fewest detected keypoints that must lie
// inside it (fit_body needs 4).
constexpr int kMinFitImageSide = 32;
constexpr int kMinKeypointsInImage = 4;
// pd::Error naming `where` unless at least kMinKeypointsInImage keypoints of confidence > 0.1
// lie inside the width x height image (pixel centres at integers) and all of them are finite.
void check_keypoints_in_image(const PersonKeypoints& kp, const std::string& where, int width, int height);

struct FitSession {
  FitRequest inputs;                   // the inputs' paths absolute ("" for one edited in the app)
  // Where the inputs came from (session.json "sources"), and the ones edited in the app, which
  // save_session writes into the session folder.
  InputSource image_source, mask_source, keypoints_source, person_mask_source;
  Mask edited_mask;                    // when mask_source.edited (binary, image pixels)
  PersonKeypoints edited_keypoints;    // when keypoints_source.edited (image pixels)
  int image_width = 0, image_height = 0;
  CropTransform crop;                  // original px -> crop px (crop_size)
  Camera camera;                       // crop frame (crop_size)
  Camera camera_original;              // the same camera in original image pixels
  PersonKeypoints keypoints_crop;      // the person used, in crop pixels
  BodyParams body;
  std::string body_path, model_source;
  std::vector<float> code;             // outfit code (empty when not fitted)
  std::vector<float> points;           // N*3 world, image pose
  std::vector<uint8_t> visible;        // N
  double reproj_px = 0;                // mean keypoint reprojection error, original image px
  double reproj_px_crop = 0;
  double mask_iou = 0;
  double outside_mask = 0;  // fraction of the outfit's splatted pixels outside the cloth mask
  double seconds_body = 0, seconds_outfit = 0, seconds = 0;
  int outfit_image_size = 256;
  ImageU8 overlay;                     // crop with body + points (written as overlay.png; not reloaded)
  nlohmann::json video;                // a video's fit of every frame (null for one image; core/fit/video_fit.h)
};

// Runs everything on in-memory inputs (the request gives the options; its paths are not read);
// publishes the body and the outfit cloud while it optimises.
FitSession run_fit(const FitRequest& request, const FitInputs& inputs, JobContext* ctx = nullptr,
                   Snapshot<BodyFitState>* body_snapshot = nullptr, Snapshot<OutfitFitState>* outfit_snapshot = nullptr);
// The same on the files the request names (load_fit_inputs).
FitSession run_fit(const FitRequest& request, JobContext* ctx = nullptr, Snapshot<BodyFitState>* body_snapshot = nullptr,
                   Snapshot<OutfitFitState>* outfit_snapshot = nullptr);

// The crop of FACTS for an image of size w x h from keypoints and/or a mask.
CropTransform working_crop(const PersonKeypoints* keypoints, const Mask* mask, int size, double margin);
// The same crop resampled to `size` x `size` (e.g. the body fit's crop at the outfit fit's size).
CropTransform scaled_crop(const CropTransform& crop, int size);
// The keypoints in crop pixels.
PersonKeypoints keypoints_in_crop(const PersonKeypoints& keypoints, const CropTransform& crop);

}  // namespace pd
