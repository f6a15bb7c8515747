// Subcommands: fit-body, fit, retarget, make-sample, make-capture, eval-geometry; bench fit-body, bench fit-outfit,
// bench photo-set.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.h"
#include "core/body/body.h"
#include "core/eval/eval_geometry.h"
#include "core/eval/fit_bench.h"
#include "core/eval/make_capture.h"
#include "core/eval/make_sample.h"
#include "core/eval/photo_set.h"
#include "core/fit/body_params_check.h"
#include "core/fit/fit_session.h"
#include "core/fit/retarget.h"
#include "core/io/session_io.h"
#include "core/util/error.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd::app {

namespace {

struct FitOpts {
  FitRequest req;
  std::string out;
  std::string mask_format = "auto";
  std::vector<int> classes;
};

void add_fit_inputs(CLI::App* s, FitOpts& o, bool cloth_mask) {
  s->add_option("--image", o.req.image, "Photo (PNG/JPEG) or video file")->required();
  s->add_option("--frame", o.req.frame, "Frame of a video input (0-based)");
  s->add_option("--keypoints", o.req.keypoints, "OpenPose JSON (BODY_25 or COCO-18)")->required();
  s->add_option("--person", o.req.person, "Person index in the keypoint file (-1: the largest)");
  s->add_option("--body", o.req.body_path, "Body model .npz (default: the bundled body)");
  s->add_option("--body-config", o.req.body_config, "Body-fit config (default assets/configs/fit_body.json)");
  s->add_option("--out", o.out, "Session folder to write")->required();
  if (cloth_mask) {
    s->add_option("--mask", o.req.mask, "Cloth mask: binary PNG, parsing label map, or RGBA (alpha minus red)")->required();
    s->add_option("--mask-format", o.mask_format, "auto | binary | labels | rgba")->capture_default_str();
    s->add_option("--classes", o.classes, "Parsing label ids that count as clothing (default 5 6 7 9 10 12)");
    s->add_option("--person-mask", o.req.person_mask, "Optional person silhouette (binary) for the body fit");
    s->add_option("--model", o.req.model_path, "Draping model (default: the shipped one)");
    s->add_option("--outfit-config", o.req.outfit_config, "Outfit-fit config (default assets/configs/fit_outfit.json)");
  } else {
    s->add_option("--mask", o.req.person_mask, "Optional person silhouette (binary) for the silhouette term");
  }
}

void finish_opts(FitOpts& o) {
  o.req.mask_options.format = parse_mask_format(o.mask_format);
  if (!o.classes.empty()) o.req.mask_options.classes = o.classes;
}

BodyParams parse_body_params(const std::string& preset, const std::vector<float>& betas, const BodyParams& base) {
  BodyParams p = base;
  if (!preset.empty()) {
    BodyParams pr = pose_preset(preset);
    p.pose = pr.pose;
    p.trans = pr.trans;
  }
  if (!betas.empty()) {
    if (betas.size() > 10) throw_error("--betas", "at most 10 values");
    p.betas.fill(0.0f);
    for (size_t i = 0; i < betas.size(); ++i) p.betas[i] = betas[i];
    try {
      check_body_params(p, "--betas");
    } catch (const Error&) {
      throw_error("--betas", "expected finite shape coefficients within +-" + std::to_string(int(kMaxAbsBeta)) +
                                 " (standard deviations), got " + [&] {
                                   std::string r;
                                   for (float b : betas) {
                                     char v[32];
                                     std::snprintf(v, sizeof v, "%g", static_cast<double>(b));
                                     r += (r.empty() ? "" : ",") + std::string(v);
                                   }
                                   return r;
                                 }());
    }
  }
  return p;
}

}  // namespace

void add_fit_commands(Commands& c) {
  {
    auto o = std::make_shared<FitOpts>();
    CLI::App* s = c.root.add_subcommand("fit-body", "SMPLify-style body fit to OpenPose keypoints (writes a session)");
    add_fit_inputs(s, *o, false);
    s->callback([o] {
      finish_opts(*o);
      check_session_folder_target(o->out);  // before the fit, not after it
      o->req.fit_outfit = false;
      FitSession session;
      run_with_progress_bar("fit-body", [&](JobContext& ctx) { session = run_fit(o->req, &ctx); });
      save_session(o->out, session);
      std::printf("body fit: mean reprojection error %.2f px (%.2f px in the %d px crop), %.2f s\n", session.reproj_px,
                  session.reproj_px_crop, session.crop.size, session.seconds_body);
      nlohmann::json j = {{"reproj_px", session.reproj_px}, {"reproj_px_crop", session.reproj_px_crop},
                          {"seconds", session.seconds}, {"session", o->out}};
      std::printf("%s\n", j.dump().c_str());
    });
  }
  {
    auto o = std::make_shared<FitOpts>();
    CLI::App* s = c.root.add_subcommand("fit", "Body fit + outfit-code fit from one image (writes a session folder)");
    add_fit_inputs(s, *o, true);
    s->callback([o] {
      finish_opts(*o);
      check_session_folder_target(o->out);  // before the fit, not after it
      FitSession session;
      run_with_progress_bar("fit", [&](JobContext& ctx) { session = run_fit(o->req, &ctx); });
      save_session(o->out, session);
      std::printf("fit: reprojection %.2f px, mask IoU %.3f (%.1f%% of the outfit's pixels outside the mask), body %.2f s, "
                  "outfit %.2f s; session %s\n",
                  session.reproj_px, session.mask_iou, 100.0 * session.outside_mask, session.seconds_body,
                  session.seconds_outfit, o->out.c_str());
      nlohmann::json j = {{"reproj_px", session.reproj_px}, {"mask_iou", session.mask_iou},
                          {"outside_mask", session.outside_mask},
                          {"seconds", session.seconds}, {"session", o->out}};
      std::printf("%s\n", j.dump().c_str());
    });
  }
  {
    struct Opts {
      std::string session, preset, out, model;
      std::vector<float> betas;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("retarget", "Drape a fitted outfit on a new pose / body shape (PNG or PLY)");
    s->add_option("--session", o->session, "Session folder written by `fit`")->required();
    s->add_option("--preset", o->preset, "Pose preset name (default: the fitted pose)");
    s->add_option("--betas", o->betas, "Shape coefficients (up to 10; default: the fitted shape)")->delimiter(',');
    s->add_option("--model", o->model, "Draping model (default: the session's)");
    s->add_option("--out", o->out, "Output .png (render through the session camera) or .ply")->required();
    s->callback([o] {
      FitSession session = load_session(o->session);
      BodyParams p = parse_body_params(o->preset, o->betas, session.body);
      write_retarget(session, p, o->out, o->model);
      std::printf("%s\n", nlohmann::json({{"out", o->out}, {"points", session.points.size() / 3}}).dump().c_str());
    });
  }
  {
    auto o = std::make_shared<SampleOptions>();
    auto dir = std::make_shared<std::string>();
    CLI::App* s = c.root.add_subcommand("make-sample", "Synthesize the bundled sample photo, mask and keypoints");
    s->add_option("--out", *dir, "Output folder (the bundled sample is assets/samples)")->required();
    s->add_option("--seed", o->seed, "Seed")->capture_default_str();
    s->add_option("--class", o->outfit_class, "Garment-template class")->capture_default_str();
    s->add_option("--width", o->width, "Image width")->capture_default_str();
    s->add_option("--height", o->height, "Image height")->capture_default_str();
    s->add_option("--body", o->body_path, "Body model .npz (default: the bundled body)");
    s->callback([o, dir] {
      nlohmann::json truth = make_sample(*dir, *o);
      std::printf("%s\n", nlohmann::json({{"out", *dir}, {"mask_pixels", truth["mask_pixels"]}}).dump().c_str());
    });
  }
  {
    auto o = std::make_shared<MakeCaptureOptions>();
    CLI::App* s = c.root.add_subcommand(
        "make-capture", "Synthesize a capture folder: a dressed person turning in place, held-out cameras and poses");
    s->add_option("--out", o->out, "Capture folder to write")->required();
    s->add_option("--outfit", o->outfit, "Outfit N of the generator's draw for the seed (N >= 0)");
    s->add_flag("--random", o->random, "A random outfit from the seed (instead of --outfit)");
    s->add_option("--seed", o->seed, "Seed")->capture_default_str();
    s->add_option("--class", o->outfit_class, "Restrict the outfit to one garment class");
    s->add_option("--frames", o->frames, "Training frames (the 360-degree turn)")->capture_default_str();
    s->add_option("--size", o->size, "Frame width and height in pixels")->capture_default_str();
    s->add_option("--heldout-camera", o->heldout_camera, "Frames from the held-out camera")->capture_default_str();
    s->add_option("--heldout-pose", o->heldout_pose, "Frames in held-out poses")->capture_default_str();
    s->add_option("--slow", o->slow, "Consecutive frames of a held-out motion at a quarter speed")
        ->capture_default_str();
    s->add_option("--body", o->body_path, "Body model .npz (default: the bundled body)");
    s->add_option("--garment-config", o->garment_config, "Garment generator config (default assets/configs/garments.json)");
    s->callback([o] {
      nlohmann::json info;
      run_with_progress_bar("make-capture", [&](JobContext& ctx) { info = make_capture(*o, &ctx); });
      std::printf("%s\n", nlohmann::json({{"out", o->out},
                                          {"frames", info["frames"].size()},
                                          {"outfit_class", info["outfit_class"]}})
                              .dump()
                              .c_str());
    });
  }
  {
    auto o = std::make_shared<EvalGeometryOptions>();
    auto json = std::make_shared<bool>(false);
    auto gt_body = std::make_shared<bool>(false);
    CLI::App* s = c.root.add_subcommand("eval-geometry",
                                        "Single-image geometry benchmark on held-out outfits (ours vs body-offset baseline)");
    s->add_option("--data", o->data, "Held-out garment dataset folder")->required();
    s->add_option("--model", o->model, "Draping model (default: the shipped one)");
    s->add_option("--outfit-config", o->outfit_config, "Outfit-fit config (default assets/configs/fit_outfit.json)");
    s->add_option("--outfits", o->max_outfits, "Evaluate at most this many outfits (0 = all)");
    s->add_option("--poses", o->max_poses, "Unseen poses per outfit (0 = all but the fitting one)");
    s->add_flag("--true-body", *gt_body, "Use the true body of the fitting image instead of fitting it");
    s->add_option("--sharpen-strength", o->sharpen_strength,
                  "Step of the sharpened prediction reported beside the raw one (0..1, 1 = onto its local surfaces)")
        ->check(CLI::Range(0.0, 1.0));
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([o, json, gt_body] {
      o->fit_body = !*gt_body;
      nlohmann::json j;
      run_with_progress_bar("eval-geometry", [&](JobContext& ctx) { j = eval_geometry(*o, &ctx); });
      if (*json) {
        std::printf("%s\n", j.dump().c_str());
      } else {
        std::printf("chamfer_m2 %.3g (baseline %.3g) over %d outfits / %d samples\n", j["chamfer_m2"].get<double>(),
                    j["baseline_chamfer_m2"].get<double>(), j["outfits"].get<int>(), j["samples"].get<int>());
        for (auto& [k, v] : j["per_class"].items())
          std::printf("  %-12s %.3g (baseline %.3g)\n", k.c_str(), v["chamfer_m2"].get<double>(),
                      v["baseline_chamfer_m2"].get<double>());
      }
    });
  }
  {
    auto o = std::make_shared<PhotoSetOptions>();
    auto no_person = std::make_shared<bool>(false);
    CLI::App* s = c.bench.add_subcommand(
        "photo-set", "The fit over a set of real photos (photo_set.json): per-photo and mean mask IoU, keypoint error (JSON)");
    s->add_option("--set", o->set_dir, "Folder with photo_set.json (assets/devset/make_devset.py builds one)")->required();
    s->add_option("--only", o->only, "Only these photos (names, comma-separated)");
    s->add_flag("--no-person-masks", *no_person, "Ignore the photos' person masks (no silhouette term in the body fit)");
    s->add_option("--body-config", o->body_config, "Body-fit config (default assets/configs/fit_body.json)");
    s->add_option("--outfit-config", o->outfit_config, "Outfit-fit config (default assets/configs/fit_outfit.json)");
    s->add_option("--overlays", o->overlays, "Write each photo's overlay (fitted body + visible points) into this folder");
    s->callback([o, no_person] {
      o->person_masks = !*no_person;
      nlohmann::json j;
      run_with_progress_bar("photo-set", [&](JobContext& ctx) { j = bench_photo_set(*o, &ctx); });
      std::printf("%s\n", j.dump(1).c_str());
    });
  }
  {
    auto o = std::make_shared<BenchFitOptions>();
    auto json = std::make_shared<bool>(false);
    CLI::App* s = c.bench.add_subcommand("fit-body", "Body fit on the bundled sample: median seconds");
    s->add_option("--runs", o->runs, "Runs")->capture_default_str();
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([o, json] {
      nlohmann::json j = bench_fit_body(*o);
      std::printf("%s\n", *json ? j.dump().c_str() : j.dump(2).c_str());
    });
  }
  {
    auto o = std::make_shared<BenchFitOptions>();
    auto json = std::make_shared<bool>(false);
    CLI::App* s = c.bench.add_subcommand("fit-outfit", "Outfit-code fit (full schedule, 8192 points) on the bundled sample");
    s->add_option("--runs", o->runs, "Runs")->capture_default_str();
    s->add_option("--model", o->model, "Draping model (default: the shipped one)");
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([o, json] {
      nlohmann::json j = bench_fit_outfit(*o);
      std::printf("%s\n", *json ? j.dump().c_str() : j.dump(2).c_str());
    });
  }
}

}  // namespace pd::app
