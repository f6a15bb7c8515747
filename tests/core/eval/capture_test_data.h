// Shared set-up of the tests that make synthetic captures (tests/core/eval): a garment config
// with a short cloth schedule and small meshes, the options of a small capture, and a short
// outfit-fit config. Files go into the test's own folder.
#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/appearance/capture.h"
#include "core/eval/make_capture.h"
#include "core/fit/fit_session.h"
#include "core/fit/outfit_drape.h"
#include "core/garment/templates.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd_test {

// The default garment config with a short schedule and small meshes (fast simulation);
// written to dir/garments_fast.json, whose path is returned.
inline std::string fast_garment_config(const std::string& dir) {
  nlohmann::json c = pd::load_garment_config();
  c["sim"]["substeps"] = 3;
  c["schedule"]["rest_settle_frames"] = 20;
  c["schedule"]["transition_frames"] = 6;
  c["schedule"]["max_transition_frames"] = 12;
  c["schedule"]["max_body_step_m"] = 0.05;
  c["schedule"]["settle_frames"] = 4;
  c["schedule"]["relax_iterations"] = 5;
  c["schedule"]["strain_iterations"] = 50;
  c["target_vertices"] = {1100, 1200};
  const std::string path = dir + "/garments_fast.json";
  pd::write_file_atomic(path, c.dump());
  return path;
}

// A capture of the first outfit of `outfit_class`: `frames` training frames at `size` px, one
// held-out camera, `heldout_pose` held-out poses, one simulated keyframe step.
inline pd::MakeCaptureOptions small_capture(const std::string& out, const std::string& outfit_class, uint64_t seed,
                                            int frames, int size, int heldout_pose, const std::string& garment_config) {
  pd::MakeCaptureOptions o;
  o.out = out;
  o.outfit = 0;
  o.outfit_class = outfit_class;
  o.seed = seed;
  o.frames = frames;
  o.heldout_camera = 1;
  o.heldout_pose = heldout_pose;
  o.slow = 2;
  o.size = size;
  o.garment_config = garment_config;
  return o;
}

// The shipped outfit-fit config with fewer iterations; written to dir/fit_outfit_fast.json.
inline std::string fast_outfit_config(const std::string& dir) {
  nlohmann::json j = pd::parse_json(pd::read_file(pd::asset_path("configs/fit_outfit.json")), "fit_outfit.json");
  j["coarse_iterations"] = 30;
  j["refine_iterations"] = 20;
  j["start_pool"] = 16;
  const std::string p = dir + "/fit_outfit_fast.json";
  pd::write_file_atomic(p, j.dump());
  return p;
}

// A one-photo fit session (as the photo fit writes it) of the capture's frame `frame`, with the
// frame's true body as its fit, a `crop_size` crop and the draping model's first training code.
// Written to `session_dir`; the session is returned.
inline pd::FitSession photo_session_of_frame(const std::string& capture_dir, const std::string& frame,
                                             const std::string& session_dir, int crop_size = 128) {
  const pd::Capture cap = pd::load_capture(capture_dir);
  const pd::CaptureFrame* fr = nullptr;
  for (const auto& f : cap.frames)
    if (f.name == frame) fr = &f;
  if (!fr || !fr->has_truth || !fr->has_keypoints) pd::throw_error(capture_dir, "no frame " + frame + " with truth and keypoints");
  pd::FitSession fit;
  const std::string base = capture_dir + "/" + frame;
  fit.inputs.image = base + ".png";
  fit.inputs.mask = base + "_cloth.png";
  fit.inputs.keypoints = base + "_keypoints.json";
  fit.image_source.path = fit.inputs.image;
  fit.mask_source.path = fit.inputs.mask;
  fit.keypoints_source.path = fit.inputs.keypoints;
  fit.image_width = cap.width;
  fit.image_height = cap.height;
  fit.crop = pd::working_crop(&fr->keypoints, &fr->cloth, crop_size, 1.2);
  fit.camera = fr->camera.transformed(fit.crop.scale, fit.crop.dx, fit.crop.dy, crop_size, crop_size);
  fit.camera_original = fr->camera;
  fit.keypoints_crop = pd::keypoints_in_crop(fr->keypoints, fit.crop);
  fit.body = fr->body;
  fit.body_path = pd::default_body_path();
  const pd::OutfitModel model = pd::load_outfit_model("", fit.body_path);
  const torch::Tensor c0 = model.codes[0].contiguous();
  fit.code.assign(c0.data_ptr<float>(), c0.data_ptr<float>() + c0.numel());
  pd::save_session(session_dir, fit);
  return fit;
}

}  // namespace pd_test
