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
#include "core/appearance/neural_render.h"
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
  s->add_option("--body", t.body_mode, "Bodies of the frames: truth (truth.json) or fit (body fit on the keypoints)")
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
    s->add_option("--capture", *capture, "Capture folder (make-capture layout); several with --prior")->required();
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
      std::string pose = "a-pose", pose_file, camera = "front", out, body, drape_model, capture, frame;
      std::vector<float> betas;
      int size = 512;
      double elevation = 0;
      std::vector<float> background{1, 1, 1};
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("render-outfit", "Neural render of a captured outfit on a new pose and shape");
    s->add_option("--appearance", o->appearances, "Appearance file(s) (capture-appearance); several are drawn side by side")
        ->required();
    s->add_option("--pose", o->pose, "Pose preset")->capture_default_str();
    s->add_option("--pose-file", o->pose_file, "Pose JSON {\"pose\":[72], \"trans\":[3], \"betas\":[..]} (overrides --pose)");
    s->add_option("--betas", o->betas, "Shape coefficients (up to 10; default: the captured body's)")->delimiter(',');
    s->add_option("--camera", o->camera, "front, side, back or orbit:DEG")->capture_default_str();
    s->add_option("--elevation", o->elevation, "Camera elevation in degrees")->capture_default_str();
    s->add_option("--size", o->size, "Image width in pixels (square unless --frame)")->capture_default_str();
    s->add_option("--background", o->background, "Background colour r,g,b in [0,1]")->delimiter(',')->expected(3);
    s->add_option("--capture", o->capture, "Capture folder: with --frame, render that frame's true body and camera");
    s->add_option("--frame", o->frame, "Frame name in --capture (e.g. heldout_pose/0003): the true frame comes first");
    s->add_option("--body-model", o->body, "Body model .npz (default: the bundled body)");
    s->add_option("--drape-model", o->drape_model, "Draping model (default: the shipped one)");
    s->add_option("--out", o->out, "Output PNG")->required();
    s->callback([o] {
      if (o->size < 32 || o->size > 4096) throw_error("--size", "expected 32..4096 pixels");
      if (o->capture.empty() != o->frame.empty()) throw_error("--frame", "--capture and --frame go together");
      const std::array<float, 3> bg{o->background[0], o->background[1], o->background[2]};
      std::vector<ImageU8> panels;
      BodyParams p;
      Camera cam;
      bool have_view = false;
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
        p = fr->body;
        cam = fr->camera;
        have_view = true;
        ImageU8 truth = fr->rgb;
        for (size_t i = 0; i < fr->person.data.size(); ++i)
          if (!fr->person.data[i])
            for (int ch = 0; ch < 3; ++ch) truth.data[3 * i + ch] = uint8_t(std::lround(255.0f * bg[ch]));
        panels.push_back(truth);
      }
      for (const std::string& path : o->appearances) {
        AppearanceRenderer r(path, o->body, o->drape_model);
        if (!have_view) {
          p = o->pose_file.empty() ? pose_preset(o->pose) : load_pose_file(o->pose_file);
          const bool file_betas =
              !o->pose_file.empty() && std::any_of(p.betas.begin(), p.betas.end(), [](float b) { return b != 0; });
          if (!o->betas.empty()) {
            if (o->betas.size() > 10) throw_error("--betas", "at most 10 values");
            p.betas.fill(0.0f);
            std::copy(o->betas.begin(), o->betas.end(), p.betas.begin());
          } else if (!file_betas) {
            const auto& b = r.appearance().betas;
            for (size_t i = 0; i < b.size() && i < p.betas.size(); ++i) p.betas[i] = b[i];
          }
          PosedBody posed = r.body().pose(p);
          std::array<double, 3> lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
          for (size_t i = 0; i < posed.vertices.size(); ++i) {
            lo[i % 3] = std::min(lo[i % 3], double(posed.vertices[i]));
            hi[i % 3] = std::max(hi[i % 3], double(posed.vertices[i]));
          }
          const std::array<double, 3> centre{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
          const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
          cam = Camera::orbit_view(o->size, o->size, centre, extent, parse_camera_yaw(o->camera), o->elevation);
          have_view = true;
        }
        panels.push_back(r.render(p, cam, bg).rgb);
      }
      save_image(o->out, panels.size() == 1 ? panels[0] : concat_horizontal(panels, 4));
      std::printf("%s\n", nlohmann::json({{"out", o->out}, {"panels", panels.size()}, {"width", cam.width},
                                          {"height", cam.height}})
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
