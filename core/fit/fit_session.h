// The single-image fitting pipeline and its session folder (torch-free facade for
// the CLI and the GUI):
//   image + cloth mask + OpenPose keypoints -> working crop (FACTS: square box around
//   the person x1.2, 512 px for the body fit, 256 px for the outfit fit) -> body fit ->
//   body depth map -> outfit-code fit -> session folder.
// Session folder (docs/FORMATS.md, "Fit session"): session.json (inputs referenced by
// absolute path, crop, cameras, body parameters, outfit code, metrics), outfit.ply
// (the outfit points in the image's pose, world frame), overlay.png (crop with the
// fitted body and visible points), keypoints.json (the person used, crop pixels).
#pragma once
#include <array>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/fit/body_fit.h"
#include "core/fit/camera.h"
#include "core/fit/outfit_fit.h"
#include "core/io/image_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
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
  int crop_size = 512;      // body-fit crop
  double crop_margin = 1.2;
  bool fit_outfit = true;
};

struct FitSession {
  FitRequest inputs;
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
  double seconds_body = 0, seconds_outfit = 0, seconds = 0;
  int outfit_image_size = 256;
  ImageU8 overlay;                     // crop with body + points (written as overlay.png; not reloaded)
};

// Runs everything; publishes the body and the outfit cloud while it optimises.
FitSession run_fit(const FitRequest& request, JobContext* ctx = nullptr, Snapshot<BodyFitState>* body_snapshot = nullptr,
                   Snapshot<OutfitFitState>* outfit_snapshot = nullptr);

// The crop of FACTS for an image of size w x h from keypoints and/or a mask.
CropTransform working_crop(const PersonKeypoints* keypoints, const Mask* mask, int size, double margin);

void save_session(const std::string& dir, const FitSession& session);  // atomic files
FitSession load_session(const std::string& dir);                       // pd::Error naming file and field

// Preview images: the fitted body (translucent) and the visible outfit points over `background`
// (must match camera size; nullptr = grey).
ImageU8 render_fit_overlay(const Body& body, const BodyParams& params, const Camera& camera,
                           const std::vector<float>& points, const std::vector<uint8_t>& visible,
                           const ImageU8* background);

// Retarget: drape the session's outfit on `params` (pose/shape) -> N*3 world points.
std::vector<float> retarget_outfit(const FitSession& session, const BodyParams& params, const std::string& model_path = "");

// Retarget to a file: .ply (points) or .png (body + points through the session's crop camera).
void write_retarget(const FitSession& session, const BodyParams& params, const std::string& out,
                    const std::string& model_path = "");

// PLY (binary little-endian, float x y z [+ uchar red green blue]).
void write_points_ply(const std::string& path, const std::vector<float>& points,
                      const std::vector<uint8_t>& rgb = {});
std::vector<float> read_points_ply(const std::string& path);

}  // namespace pd
