// Subcommands of video input: fit-video (body tracking + the video's outfit code, writes a
// session), eval-video (the same on make-capture folders with the truth hidden, scored).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/eval/eval_video.h"
#include "core/fit/fit_session.h"
#include "core/fit/video_fit.h"
#include "core/io/session_io.h"
#include "core/util/error.h"
#include "core/util/job.h"

namespace pd::app {

void add_video_commands(Commands& c) {
  {
    struct Opts {
      VideoFitRequest req;
      std::string frames = "0:", out, mask_format = "auto";
      std::vector<int> classes;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand(
        "fit-video", "Track the body through a video and fit one outfit code for it (writes a session folder)");
    s->add_option("--video", o->req.video, "Video file (MP4/AVI/MOV, whatever OpenCV reads) or a folder of images")
        ->required();
    s->add_option("--frames", o->frames, "Frames first:last[:stride] (positions, last inclusive; e.g. 0:299:2)")
        ->capture_default_str();
    s->add_option("--masks", o->req.masks, "Folder of cloth masks, matched to frames by the number in their names");
    s->add_flag("--propagate-masks", o->req.propagate_masks,
                "Frames without a mask get one propagated (GrabCut) from the nearest frame that has one");
    s->add_option("--mask-format", o->mask_format, "auto | binary | labels | rgba")->capture_default_str();
    s->add_option("--classes", o->classes, "Parsing label ids that count as clothing (default 5 6 7 9 10 12)");
    s->add_option("--keypoints", o->req.keypoints,
                  "Folder of OpenPose files <name>_<12-digit frame>_keypoints.json (or <image>_keypoints.json)")
        ->required();
    s->add_option("--keypoints-name", o->req.keypoints_name, "The video's <name> when the folder holds several");
    s->add_option("--person", o->req.person, "The first frame's person (-1: the largest); later frames follow it");
    s->add_option("--body", o->req.body_path, "Body model .npz (default: the bundled body)");
    s->add_option("--model", o->req.model_path, "Draping model (default: the shipped one)");
    s->add_option("--body-config", o->req.body_config, "Body-fit config (default assets/configs/fit_body.json)");
    s->add_option("--outfit-config", o->req.outfit_config, "Outfit-fit config (default assets/configs/fit_outfit.json)");
    s->add_option("--video-config", o->req.video_config, "Tracking config (default assets/configs/fit_video.json)");
    s->add_flag_function("--no-outfit", [o](std::int64_t) { o->req.fit_outfit = false; }, "Track the body only (no masks needed)");
    s->add_option("--out", o->out, "Session folder to write")->required();
    s->callback([o] {
      o->req.range = parse_frame_range(o->frames, "--frames");
      o->req.mask_options.format = parse_mask_format(o->mask_format);
      if (!o->classes.empty()) o->req.mask_options.classes = o->classes;
      check_session_folder_target(o->out);  // before the work, not after it
      FitSession session;
      run_with_progress_bar("fit-video", [&](JobContext& ctx) { session = run_video_fit(o->req, &ctx); });
      save_session(o->out, session);
      const VideoFit v = video_fit_from_json(session.video, o->out + "/video.json");
      const int fitted = v.fitted_count();
      std::printf("fit-video: %d of %zu frames tracked (%.2f s per frame), code mask IoU %.3f on %zu frames; session %s\n",
                  fitted, v.frames.size(), v.seconds_body / std::max(1, fitted), v.code_mask_iou, v.code_frames.size(),
                  o->out.c_str());
      double reproj = 0;
      for (const auto& f : v.frames) reproj += f.fitted ? f.reproj_px : 0.0;
      nlohmann::json j = {{"frames", v.frames.size()},
                          {"fitted", fitted},
                          {"reproj_px", fitted ? reproj / fitted : 0.0},
                          {"code_mask_iou", v.code_mask_iou},
                          {"seconds_per_frame", v.seconds_body / std::max(1, fitted)},
                          {"seconds", v.seconds},
                          {"session", o->out}};
      std::printf("%s\n", j.dump().c_str());
    });
  }
  {
    auto o = std::make_shared<EvalVideoOptions>();
    auto json_out = std::make_shared<bool>(false);
    CLI::App* s = c.root.add_subcommand(
        "eval-video", "Body tracking and the video's outfit code on make-capture folders, truth hidden, scored");
    s->add_option("--captures", o->captures, "make-capture folders")->required();
    s->add_option("--work-dir", o->work_dir, "Folder for the video layouts and the sessions")->required();
    s->add_option("--stride", o->stride, "Every stride-th frame of the turn")->capture_default_str();
    s->add_option("--max-frames", o->max_frames, "At most this many frames (0: all)")->capture_default_str();
    s->add_flag("--baseline", o->baseline, "Also fit every frame on its own (no tracking) for comparison");
    s->add_option("--model", o->model_path, "Draping model (default: the shipped one)");
    s->add_option("--video-config", o->video_config, "Tracking config (default assets/configs/fit_video.json)");
    s->add_option("--outfit-config", o->outfit_config, "Outfit-fit config (default assets/configs/fit_outfit.json)");
    s->add_option("--appearance-iterations", o->appearance_iterations,
                  "End to end: capture the fitted session for this many iterations and score its held-out frames (0: off)");
    s->add_option("--appearance-frames", o->appearance_frames, "At most this many fitted frames captured (0: all)");
    s->add_option("--appearance-config", o->appearance_config, "Capture trainer config (default capture_appearance.json)");
    s->add_flag("!--no-truth-appearance", o->appearance_truth, "Skip the same capture trained on the true bodies");
    s->add_option("--seed", o->seed, "Seed of the captures")->capture_default_str();
    s->add_flag("--json", *json_out, "Print the result as JSON only");
    s->callback([o, json_out] {
      if (o->stride < 1) throw_error("--stride", "expected at least 1");
      if (o->max_frames < 0) throw_error("--max-frames", "expected 0 or more");
      nlohmann::json r;
      run_with_progress_bar("eval-video", [&](JobContext& ctx) { r = eval_video(*o, &ctx); });
      std::printf("%s\n", r.dump(*json_out ? -1 : 1).c_str());
    });
  }
}

}  // namespace pd::app
