// Subcommands of the neural appearance: capture-appearance, render-outfit,
// eval-appearance; bench neural-render.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/appearance/capture.h"
#include "core/appearance/capture_train.h"
#include "core/appearance/neural_look.h"
#include "core/appearance/render_video.h"
#include "core/body/pose_sequence.h"
#include "core/fit/fit_session.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/soft_render.h"
#include "core/eval/eval_appearance.h"
#include "core/eval/neural_render_bench.h"
#include "core/io/image.h"
#include "core/util/error.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd::app {

namespace {

std::string joined_args(const CLI::App* s) {
  std::string r = s->get_name();
  for (const auto* opt : s->get_options())
    if (opt->count() > 0 && opt->get_name() != "--help") {
      r += " " + opt->get_name();
      if (opt->get_type_size() != 0)
        for (const auto& v : opt->results()) r += " " + v;
    }
  return r;
}

void add_train_options(CLI::App* s, CaptureTrainOptions& t) {
  s->add_option("--body", t.body_mode,
                "Bodies of the frames: truth (truth.json), fit (body fit on the keypoints) or fitted (fitted.json)")
      ->capture_default_str();
  s->add_option("--init", t.init, "Renderer to start from (default: the shipped prior, assets/models/renderer_prior.pt)");
  s->add_flag("--no-init", t.no_init, "Start from a fresh renderer (--renderer-config)");
  s->add_option("--renderer-config", t.renderer_config, "Renderer config for a fresh renderer (default renderer_fast.json)");
  s->add_option("--config", t.config, "Trainer config (default assets/configs/capture_appearance.json)");
  s->add_option("--body-model", t.body_path, "Body model .npz (default: the bundled body)");
  s->add_option("--drape-model", t.drape_model, "Draping model (default: the shipped one)");
  s->add_option("--iterations", t.iterations, "Training iterations (overrides the config)");
  s->add_option("--max-minutes", t.max_minutes, "Stop after this wall time (saves what it has)");
  s->add_option("--size", t.size, "Training frame width in pixels (overrides the config)");
  s->add_option("--seed", t.seed, "Seed")->capture_default_str();
}

// "front" (0), "side" (90), "back" (180) or "orbit:DEG".
double parse_camera_yaw(const std::string& s) {
  if (s == "front") return 0;
  if (s == "side") return 90;
  if (s == "back") return 180;
  if (s.rfind("orbit:", 0) == 0) {
    try {
      size_t used = 0;
      double v = std::stod(s.substr(6), &used);
      if (used == s.size() - 6) return v;
    } catch (const std::exception&) {
    }
  }
  throw_error("--camera", "expected front, side, back or orbit:DEG, got '" + s + "'");
}

}  // namespace

void add_appearance_commands(Commands& c) {
  {
    auto o = std::make_shared<NeuralRenderBenchOptions>();
    auto json = std::make_shared<bool>(false);
    CLI::App* s = c.bench.add_subcommand("neural-render",
                                         "Appearance renderer time at 256 and 512 px: shipped vs paper renderer, raster share");
    s->add_option("--repeats", o->repeats, "Timed frames per renderer and size")->capture_default_str();
    s->add_option("--warmup", o->warmup, "Untimed frames first")->capture_default_str();
    s->add_option("--config", o->shipped_config, "Shipped renderer config (default assets/configs/renderer_fast.json)");
    s->add_option("--paper-config", o->paper_config, "Paper renderer config (default assets/configs/renderer_paper.json)");
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([o, json] {
      nlohmann::json j = bench_neural_render(*o);
      std::printf("%s\n", *json ? j.dump().c_str() : j.dump(2).c_str());
    });
  }
  {
    auto o = std::make_shared<CaptureTrainOptions>();
    auto capture = std::make_shared<std::vector<std::string>>();
    CLI::App* s = c.root.add_subcommand(
        "capture-appearance", "Capture an outfit's look from a capture folder (descriptors + renderer -> appearance file)");
    s->add_option("--capture", *capture, "Capture folder (make-capture layout); several with --prior");
    s->add_option("--session", o->session, "Fit session folder (a photo's or a video's) to capture instead of --capture");
    s->add_option("--session-capture", o->session_capture,
                  "With --session: where its capture folder goes (default <out>.capture)");
    s->add_option("--person-masks", o->person_masks,
                  "With --session: person masks by frame number (default: GrabCut from the cloth mask and the fitted body)");
    s->add_option("--session-frames", o->session_frames, "With --session: at most this many of a video's frames");
    s->add_option("--out", o->out, "Appearance file to write (.pt); with --prior a renderer file")->required();
    add_train_options(s, *o);
    s->add_flag("--baseline", o->baseline, "Body descriptors only (no outfit points): the StylePeople-like baseline");
    s->add_flag("--prior", o->prior, "Train the renderer across all --capture folders and write it (the renderer prior)");
    s->add_flag("--resume", o->resume, "Continue from <out>.ckpt when it exists");
    s->callback([o, capture, s] {
      o->captures = *capture;
      o->command = "pointdrape " + joined_args(s);
      CaptureTrainResult r;
      run_with_progress_bar("capture-appearance", [&](JobContext& ctx) { r = capture_appearance(*o, &ctx); });
      nlohmann::json last = r.log.empty() ? nlohmann::json::object() : r.log.back();
      last["out"] = o->out;
      std::printf("%s\n", last.dump().c_str());
    });
  }
  {
    struct Opts {
      std::vector<std::string> appearances;
      std::string pose = "a-pose", pose_file, camera = "front", out, body, drape_model, capture, frame, session, sequence;
      std::vector<float> betas;
      int size = 512, frames = 0;
      double elevation = 0, fps = 0;
      bool turntable = false;
      std::vector<float> background{1, 1, 1};
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand(
        "render-outfit",
        "Render a captured outfit (neural) or a session's outfit points on a new pose and shape: a PNG, a turntable or "
        "a pose-sequence video");
    s->add_option("--appearance", o->appearances, "Appearance file(s) (capture-appearance); several are drawn side by side");
    s->add_option("--session", o->session,
                  "Fit session folder (pointdrape fit): without --appearance, its outfit points re-draped over the shaded "
                  "body (CPU renderer); its fitted pose and shape are the default");
    CLI::Option* pose_opt = s->add_option("--pose", o->pose, "Pose preset")->capture_default_str();
    s->add_option("--pose-file", o->pose_file, "Pose JSON {\"pose\":[72], \"trans\":[3], \"betas\":[..]} (overrides --pose)");
    s->add_option("--betas", o->betas, "Shape coefficients (up to 10; default: the captured body's)")->delimiter(',');
    s->add_option("--camera", o->camera, "front, side, back or orbit:DEG (a turntable starts there)")->capture_default_str();
    s->add_option("--elevation", o->elevation, "Camera elevation in degrees")->capture_default_str();
    s->add_option("--size", o->size, "Image width in pixels (square unless --frame; even for a video)")->capture_default_str();
    s->add_option("--background", o->background, "Background colour r,g,b in [0,1]")->delimiter(',')->expected(3);
    s->add_option("--capture", o->capture, "Capture folder: with --frame, render that frame's true body and camera");
    s->add_option("--frame", o->frame, "Frame name in --capture (e.g. heldout_pose/0003): the true frame comes first");
    s->add_flag("--turntable", o->turntable, "A video of the camera circling the body once (--frames, --fps)");
    s->add_option("--sequence", o->sequence,
                  "A video of a pose sequence: a file (.npz AMASS or .json) or preset names separated by commas (a loop)");
    s->add_option("--frames", o->frames, "Video frames (turntable: 60; preset loop: 60; a file: all of its frames)");
    s->add_option("--fps", o->fps, "Video frame rate (default 30; a pose-sequence file: its own)");
    s->add_option("--body-model", o->body, "Body model .npz (default: the bundled body)");
    s->add_option("--drape-model", o->drape_model, "Draping model (default: the shipped one, or the session's)");
    s->add_option("--out", o->out, "Output: .png (a still) or .mp4 / .avi (--turntable, --sequence)")->required();
    s->callback([o, pose_opt] {
      if (o->size < 32 || o->size > 4096) throw_error("--size", "expected 32..4096 pixels");
      if (o->capture.empty() != o->frame.empty()) throw_error("--frame", "--capture and --frame go together");
      if (o->appearances.empty() && o->session.empty()) throw_error("render-outfit", "give --appearance or --session");
      if (!o->appearances.empty() && !o->session.empty())
        throw_error("--session", "draws a session's points; with --appearance leave it out");
      const bool video = o->turntable || !o->sequence.empty();
      if (o->turntable && !o->sequence.empty()) throw_error("--turntable", "choose --turntable or --sequence");
      if (video && (o->appearances.size() > 1 || !o->frame.empty()))
        throw_error("--turntable/--sequence", "a video takes one --appearance (or --session) and no --frame");
      if (video && !VideoWriter::is_video_path(o->out)) throw_error("--out", "a video needs a .mp4 or .avi file");
      if (!video && VideoWriter::is_video_path(o->out))
        throw_error("--out", "a video file needs --turntable or --sequence (else write a .png)");
      if (video && o->size % 2) throw_error("--size", "a video needs an even size");
      if (o->frames < 0 || o->frames > 10000) throw_error("--frames", "expected 1..10000");
      const std::array<float, 3> bg{o->background[0], o->background[1], o->background[2]};
      const std::array<uint8_t, 3> bg8{uint8_t(std::lround(255 * std::clamp(bg[0], 0.f, 1.f))),
                                       uint8_t(std::lround(255 * std::clamp(bg[1], 0.f, 1.f))),
                                       uint8_t(std::lround(255 * std::clamp(bg[2], 0.f, 1.f)))};

      // What draws a frame: the neural looks, or the session's points over the shaded body.
      std::vector<std::unique_ptr<NeuralLook>> looks;
      for (const std::string& path : o->appearances) {
        looks.push_back(std::make_unique<NeuralLook>());
        looks.back()->load(path, o->body, o->drape_model);
      }
      std::unique_ptr<FitSession> session;
      std::unique_ptr<OutfitModel> model;
      if (!o->session.empty()) {
        session = std::make_unique<FitSession>(load_session(o->session));
        if (session->code.empty()) throw_error(o->session, "the session has no fitted outfit code");
        std::string mp = o->drape_model;
        if (mp.empty()) mp = session->model_source.rfind("untrained:", 0) == 0 ? session->model_source.substr(10) : session->model_source;
        model = std::make_unique<OutfitModel>(load_outfit_model(mp, o->body.empty() ? session->body_path : o->body));
      }
      const std::string body_path = !o->body.empty() ? o->body : session && !session->body_path.empty() ? session->body_path : default_body_path();
      const Body body(body_path);
      const std::vector<unsigned> faces = body.faces();

      // The base pose and shape.
      BodyParams p = o->pose_file.empty() ? pose_preset(o->pose) : load_pose_file(o->pose_file);
      if (session && o->pose_file.empty() && pose_opt->count() == 0) p = session->body;
      const bool file_betas =
          !o->pose_file.empty() && std::any_of(p.betas.begin(), p.betas.end(), [](float b) { return b != 0; });
      if (!o->betas.empty()) {
        if (o->betas.size() > 10) throw_error("--betas", "at most 10 values");
        p.betas.fill(0.0f);
        std::copy(o->betas.begin(), o->betas.end(), p.betas.begin());
      } else if (!file_betas && !looks.empty()) {
        p.betas = looks[0]->betas();
      }

      // Every frame's pose and camera.
      std::vector<BodyParams> poses;
      std::vector<Camera> cams;
      std::vector<ImageU8> truth;  // --capture --frame: the true frame first
      double fps = o->fps > 0 ? o->fps : 30.0;
      const double yaw0 = parse_camera_yaw(o->camera);
      if (!o->frame.empty()) {
        CaptureLoadOptions lo;
        lo.width = o->size;
        lo.splits = {o->frame.substr(0, o->frame.find('/'))};
        Capture cap = load_capture(o->capture, lo);
        const CaptureFrame* fr = nullptr;
        for (const auto& f : cap.frames)
          if (f.name == o->frame) fr = &f;
        if (!fr) throw_error(o->capture + "/capture.json", "no frame named '" + o->frame + "'");
        if (!fr->has_truth) throw_error(o->capture + "/truth.json", "no true body and camera for " + o->frame);
        poses = {fr->body};
        cams = {fr->camera};
        ImageU8 t = fr->rgb;
        for (size_t i = 0; i < fr->person.data.size(); ++i)
          if (!fr->person.data[i])
            for (int ch = 0; ch < 3; ++ch) t.data[3 * i + ch] = bg8[ch];
        truth.push_back(t);
      } else if (!o->sequence.empty()) {
        const PoseSequence seq = render_pose_sequence(o->sequence, o->frames > 0 ? o->frames : 60, o->fps);
        fps = seq.fps;
        Bounds b;
        const BodyParams& first = seq.frames[0];
        for (const BodyParams& f : seq.frames) {
          BodyParams q = f;
          q.betas = p.betas;
          q.trans = {0.0f, f.trans[1] - first.trans[1], 0.0f};  // in place
          b.add(body.pose(q).vertices);
          poses.push_back(q);
        }
        cams.assign(poses.size(), framing_camera(b, o->size, o->size, yaw0, o->elevation));
      } else {
        Bounds b;
        b.add(body.pose(p).vertices);
        const int n = o->turntable ? (o->frames > 0 ? o->frames : 60) : 1;
        for (int i = 0; i < n; ++i) {
          poses.push_back(p);
          cams.push_back(framing_camera(b, o->size, o->size, yaw0 + 360.0 * i / n, o->elevation));
        }
      }

      const auto frame = [&](int i) {
        const BodyParams& q = poses[size_t(i)];
        const Camera& cam = cams[size_t(i)];
        std::vector<ImageU8> panels = truth;
        for (const auto& look : looks) panels.push_back(composite_person(look->render(q, cam), bg8));
        if (session) {
          const PosedBody posed = body.pose(q);
          const std::vector<float> pts = drape_outfit(*model, body, q, session->code);
          SoftMesh mesh;
          mesh.vertices = &posed.vertices;
          mesh.faces = &faces;
          mesh.color = {0.75f, 0.75f, 0.78f};
          SoftPoints sp;
          sp.points = &pts;
          sp.radius_px = float(std::max(1.0, 1.2 * cam.width / 256.0));
          panels.push_back(soft_render(cam, {mesh}, {sp}, nullptr, bg8).rgb);
        }
        return panels.size() == 1 ? panels[0] : concat_horizontal(panels, 4);
      };
      RenderOutput r;
      run_with_progress_bar("render-outfit", [&](JobContext& ctx) { r = write_render(o->out, int(poses.size()), fps, frame, &ctx); });
      std::printf("%s\n", nlohmann::json({{"out", r.out},
                                          {"panels", truth.size() + looks.size() + (session ? 1 : 0)},
                                          {"width", r.width},
                                          {"height", r.height},
                                          {"frames", r.frames},
                                          {"fps", r.frames > 1 ? r.fps : 0.0},
                                          {"codec", r.codec},
                                          {"renderer", looks.empty() ? "points" : "neural"}})
                              .dump()
                              .c_str());
    });
  }
  {
    auto o = std::make_shared<EvalAppearanceOptions>();
    auto json_flag = std::make_shared<bool>(false);
    CLI::App* s = c.root.add_subcommand(
        "eval-appearance", "Appearance benchmark: capture each held-out capture (ours and the body-texture baseline), score its held-out frames");
    s->add_option("--captures", o->captures, "Capture folders (not seen by the renderer prior)")->required();
    add_train_options(s, o->train);
    s->add_option("--work-dir", o->work_dir, "Keep the appearance files here (default: a temporary folder)");
    s->add_flag("!--no-baseline", o->baseline, "Skip the baseline");
    s->add_flag("--json", *json_flag, "Print only the JSON object");
    s->callback([o, json_flag, s] {
      o->train.command = "pointdrape " + joined_args(s);
      nlohmann::json r;
      run_with_progress_bar("eval-appearance", [&](JobContext& ctx) { r = eval_appearance(*o, &ctx); });
      std::printf("%s\n", (*json_flag ? r.dump() : r.dump(1)).c_str());
    });
  }
}

}  // namespace pd::app
