// The GUI entry point (`pointdrape` with no subcommand, --screenshot/--frames),
// `render` (headless EGL) and `bench viewport`. Parses options and calls ui/ or render/.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "app/commands.h"
#include "core/fit/body_params_check.h"
#include "core/util/error.h"
#include "render/body_view.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"

namespace pd::app {
namespace {

// "800x600" -> (800, 600); pd::Error naming the option otherwise.
void parse_size(const std::string& option, const std::string& text, int& w, int& h) {
  char x = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra) || w < 16 || h < 16 || w > 8192 || h > 8192)
    throw_error(option, "expected WIDTHxHEIGHT with sides 16..8192 (e.g. 800x800), got '" + text + "'");
}

std::vector<float> parse_floats(const std::string& option, const std::string& text) {
  std::vector<float> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stof(item, &used));
      if (used != item.size() || !std::isfinite(out.back())) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw_error(option, "expected comma-separated finite numbers (e.g. 1.5,-2,0), got '" + text + "'");
    }
  }
  return out;
}

struct GuiArgs {
  std::string screenshot;
  int frames = 0;
  std::string size;
  bool no_state = false;
  std::string pose;
  bool show_points = false;
  bool headless = false;
  std::string session, dataset, appearance;
  std::string file;  // the positional argument (a desktop's "Open with": Exec=pointdrape %f)
  bool play = false;  // start playing the pose sequence FILE
};

// `pointdrape FILE`: a fit session folder or its session.json opens as --session would; any other
// file is read as a pose sequence (.npz, .json) in the Pose & Shape step: returns true for those.
bool resolve_positional(GuiArgs& g) {
  namespace fs = std::filesystem;
  if (g.file.empty()) return false;
  std::error_code ec;
  if (!fs::exists(g.file, ec))
    throw_error(g.file, "no such file or folder (expected a fit session folder, its session.json or a pose "
                        "sequence; subcommands: --help)");
  const bool session = fs::is_directory(g.file, ec) || fs::path(g.file).filename() == "session.json";
  if (session && !g.session.empty()) throw_error(g.file, "a session is already given with --session " + g.session);
  if (fs::is_directory(g.file, ec)) {
    g.session = g.file;
  } else if (session) {
    const fs::path parent = fs::path(g.file).parent_path();
    g.session = parent.empty() ? "." : parent.string();
  }
  return !session;
}

struct RenderArgs {
  std::string preset = "t-pose", size = "800x800", out, body, betas;
  bool points = false, parts = false, skeleton = false, no_body = false;
  float yaw = 0.0f, pitch = 5.0f;
  int samples = 4;
};

struct BenchArgs {
  std::string size = "1280x720";
  int frames = 300, warmup = 30;
  bool json = false;
};

}  // namespace

std::function<int()> add_gui_commands(Commands& c) {
  auto gui = std::make_shared<GuiArgs>();
  c.root.add_option("--screenshot", gui->screenshot, "GUI: write the window to this PNG after --frames frames and exit");
  c.root.add_option("--frames", gui->frames, "GUI: render this many frames (once the body has loaded), then exit")
      ->check(CLI::PositiveNumber);
  c.root.add_option("--window", gui->size, "GUI: window size WIDTHxHEIGHT (default: the last one used)");
  c.root.add_flag("--headless", gui->headless,
                  "GUI: with --frames/--screenshot, draw on EGL into an offscreen framebuffer (no X display, no input)");
  c.root.add_flag("--no-state", gui->no_state, "GUI: neither load nor save the UI state (ui_state.json)");
  c.root.add_option("--pose", gui->pose, "GUI: start in this pose preset (t-pose, walk, sit, ...)");
  c.root.add_flag("--show-points", gui->show_points, "GUI: start with the 8192 drape points shown");
  c.root.add_option("--session", gui->session,
                    "GUI: open this fit session folder (written by `pointdrape fit --out DIR`): photo, mask, "
                    "keypoints, fitted body and outfit");
  c.root.add_option("--appearance", gui->appearance,
                    "GUI: open this appearance file (capture-appearance): its neural render in the viewport (Render step)");
  c.root.add_option("file", gui->file,
                    "GUI: open this fit session folder or its session.json (as --session), or a pose sequence "
                    "(.npz as AMASS writes it, or JSON) in the Pose & Shape step");
  c.root.add_flag("--play", gui->play, "GUI: with a pose sequence FILE, start playing it");
  c.root.add_option("--dataset", gui->dataset,
                    "GUI: open this garment dataset folder (written by `pointdrape make-garments`) in the Dataset step");

  auto ra = std::make_shared<RenderArgs>();
  CLI::App* render = c.root.add_subcommand("render", "Render the body headless (EGL, no X needed) to a PNG");
  render->add_option("--preset", ra->preset, "Pose preset (t-pose, a-pose, walk, sit, arms-raised, ...)");
  render->add_option("--size", ra->size, "Image size WIDTHxHEIGHT");
  render->add_option("--out", ra->out, "Output PNG")->required();
  render->add_option("--body", ra->body, "Body model .npz (default: the bundled default body)");
  render->add_option("--betas", ra->betas, "Shape coefficients b0,b1,... (the rest 0)");
  render->add_flag("--points", ra->points, "Draw the 8192 drape points (coloured by body part)");
  render->add_flag("--parts", ra->parts, "Colour the body mesh by part");
  render->add_flag("--skeleton", ra->skeleton, "Draw joints and bones");
  render->add_flag("--no-body", ra->no_body, "Hide the mesh (e.g. points only)");
  render->add_option("--yaw", ra->yaw, "Camera yaw around the body in degrees (0 = front, 90 = body's left)");
  render->add_option("--pitch", ra->pitch, "Camera pitch in degrees (positive = from above)");
  render->add_option("--samples", ra->samples, "Multisample anti-aliasing samples")->check(CLI::Range(1, 16));
  render->callback([ra] {
    render::RenderBodyRequest req;
    req.body_path = ra->body;
    req.preset = ra->preset;
    req.out_path = ra->out;
    if (!ra->betas.empty()) req.betas = parse_floats("render: --betas", ra->betas);
    for (float b : req.betas)
      if (std::abs(b) > kMaxAbsBeta)
        throw_error("render: --betas", "expected shape coefficients within +-" + std::to_string(int(kMaxAbsBeta)) +
                                           " (standard deviations), got '" + ra->betas + "'");
    auto& o = req.options;
    parse_size("render: --size", ra->size, o.width, o.height);
    o.show_points = ra->points;
    o.color_by_part = ra->parts;
    o.show_skeleton = ra->skeleton;
    o.show_body = !ra->no_body;
    o.yaw_deg = ra->yaw;
    o.pitch_deg = ra->pitch;
    o.samples = ra->samples;
    render::render_body_png(req);
  });

  auto ba = std::make_shared<BenchArgs>();
  CLI::App* bench = c.bench.add_subcommand(
      "viewport", "Frames/s of the GUI window with the body and 8192 points (needs a display: xvfb-run)");
  bench->add_option("--size", ba->size, "Window size WIDTHxHEIGHT");
  bench->add_option("--frames", ba->frames, "Timed frames")->check(CLI::PositiveNumber);
  bench->add_option("--warmup", ba->warmup, "Untimed frames first")->check(CLI::NonNegativeNumber);
  bench->add_flag("--json", ba->json, "Print one JSON object (default: a summary line)");
  bench->callback([ba] {
    int w = 0, h = 0;
    parse_size("bench viewport: --size", ba->size, w, h);
    const std::string j = ui::bench_viewport_json(w, h, ba->frames, ba->warmup);
    if (ba->json) {
      std::printf("%s\n", j.c_str());
    } else {
      auto parsed = nlohmann::json::parse(j);
      std::printf("viewport %dx%d, %d vertices + %d points: median %.2f ms/frame (%.0f fps), p95 %.2f ms [%s]\n",
                  parsed["width"].get<int>(), parsed["height"].get<int>(), parsed["body_vertices"].get<int>(),
                  parsed["points"].get<int>(), parsed["median_frame_ms"].get<double>(),
                  parsed["fps_median"].get<double>(), parsed["p95_frame_ms"].get<double>(),
                  parsed["renderer"].get<std::string>().c_str());
    }
  });

  auto oa = std::make_shared<BenchArgs>();
  auto any_body = std::make_shared<bool>(false);
  auto fps_cap = std::make_shared<double>(0.0);
  CLI::App* outfit = c.bench.add_subcommand(
      "outfit-panel", "Live re-drapes/s and frames/s of the Outfit step while a code slider moves (needs a display)");
  outfit->add_option("--size", oa->size, "Window size WIDTHxHEIGHT");
  outfit->add_option("--frames", oa->frames, "Timed frames")->check(CLI::PositiveNumber);
  outfit->add_option("--warmup", oa->warmup, "Untimed frames first")->check(CLI::NonNegativeNumber);
  outfit->add_flag("--any-body", *any_body, "Load the draping model without checking it was trained for the body");
  outfit->add_option("--fps-cap", *fps_cap, "Pace the frames at this rate, as a display's vsync would (0 = unpaced)")
      ->check(CLI::NonNegativeNumber);
  outfit->add_flag("--json", oa->json, "Print one JSON object (default: a summary line)");
  outfit->callback([oa, any_body, fps_cap] {
    int w = 0, h = 0;
    parse_size("bench outfit-panel: --size", oa->size, w, h);
    const std::string j = ui::bench_outfit_panel_json(w, h, oa->frames, oa->warmup, *any_body, *fps_cap);
    if (oa->json) {
      std::printf("%s\n", j.c_str());
    } else {
      auto p = nlohmann::json::parse(j);
      std::printf("outfit panel %dx%d: %.1f drapes/s (%lu drapes, %lu requests coalesced, %.1f ms per back-to-back "
                  "drape), median %.2f ms/frame (%.0f fps) [%s]\n",
                  p["width"].get<int>(), p["height"].get<int>(), p["drapes_per_s"].get<double>(),
                  p["drapes"].get<unsigned long>(), p["superseded_requests"].get<unsigned long>(),
                  p["sustained_ms_per_drape"].get<double>(), p["median_frame_ms"].get<double>(),
                  p["fps_median"].get<double>(), p["renderer"].get<std::string>().c_str());
    }
  });

  auto nv = std::make_shared<BenchArgs>();
  auto nv_look = std::make_shared<std::string>();
  auto nv_side = std::make_shared<int>(256);
  auto nv_cap = std::make_shared<double>(60.0);
  auto nv_serial = std::make_shared<bool>(false);
  CLI::App* neural = c.bench.add_subcommand(
      "neural-view", "Live neural renders/s and frames/s while a pose slider moves in Pose & Shape (needs a display)");
  neural->add_option("--size", nv->size, "Window size WIDTHxHEIGHT");
  neural->add_option("--frames", nv->frames, "Timed frames")->check(CLI::PositiveNumber);
  neural->add_option("--warmup", nv->warmup, "Untimed frames first (after the first neural image)")->check(CLI::NonNegativeNumber);
  neural->add_option("--appearance", *nv_look, "Appearance file (default: a look made from the shipped renderer prior)");
  neural->add_option("--side", *nv_side, "Fixed render long side in pixels (0: adaptive)")->capture_default_str();
  neural->add_option("--fps-cap", *nv_cap, "Pace the frames at this rate (0 = unpaced)")->capture_default_str();
  neural->add_flag("--serial", *nv_serial, "One request at a time through drape and render (no overlap): the comparison");
  neural->add_flag("--json", nv->json, "Print one JSON object (default: a summary line)");
  neural->callback([nv, nv_look, nv_side, nv_cap, nv_serial] {
    int w = 0, h = 0;
    parse_size("bench neural-view: --size", nv->size, w, h);
    const std::string j = ui::bench_neural_view_json(w, h, nv->frames, nv->warmup, *nv_look, *nv_side, *nv_cap, *nv_serial);
    if (nv->json) {
      std::printf("%s\n", j.c_str());
    } else {
      auto p = nlohmann::json::parse(j);
      std::printf("neural view %dx%d: %.1f renders/s at %.0f px (%.1f ms: drape %.1f, render %.1f), median %.2f ms/frame "
                  "(%.0f fps)\n",
                  p["width"].get<int>(), p["height"].get<int>(), p["neural_renders_per_s"].get<double>(),
                  p["render_long_side_median"].get<double>(), p["median_neural_ms"].get<double>(),
                  p["median_drape_ms"].get<double>(), p["median_render_ms"].get<double>(),
                  p["median_frame_ms"].get<double>(), p["fps_median"].get<double>());
    }
  });

  auto fl = std::make_shared<BenchArgs>();
  auto fl_cap = std::make_shared<double>(60.0);
  auto fl_cfg = std::make_shared<std::string>();
  auto fl_app = std::make_shared<bool>(false);
  auto fl_draw_all = std::make_shared<bool>(false);
  CLI::App* fit_live = c.bench.add_subcommand(
      "fit-live", "Outfit cloud updates/s and frames/s while the GUI fits the bundled sample (needs a display)");
  fit_live->add_option("--size", fl->size, "Window size WIDTHxHEIGHT");
  fit_live->add_option("--fps-cap", *fl_cap, "Pace the frames at this rate, as a display's vsync would (0 = unpaced)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  fit_live->add_option("--outfit-config", *fl_cfg, "Outfit-fit config (default: the full schedule)");
  fit_live->add_flag("--app-pacing", *fl_app,
                     "Pace the frames as the interactive app does (redraw when due or on input) instead of --fps-cap");
  fit_live->add_flag("--draw-every-frame", *fl_draw_all,
                     "Draw every frame, also those that would show the same pixels (for comparison)");
  fit_live->add_flag("--json", fl->json, "Print one JSON object (default: a summary line)");
  fit_live->callback([fl, fl_cap, fl_cfg, fl_app, fl_draw_all] {
    int w = 0, h = 0;
    parse_size("bench fit-live: --size", fl->size, w, h);
    const std::string j = ui::bench_fit_live_json(w, h, *fl_cap, *fl_cfg, *fl_app, !*fl_draw_all);
    if (fl->json) {
      std::printf("%s\n", j.c_str());
    } else {
      auto p = nlohmann::json::parse(j);
      std::printf("fit live %dx%d: %.1f outfit updates/s over %.1f s, median %.1f ms/frame (%.0f fps), fit %.1f s [%s]\n",
                  p["width"].get<int>(), p["height"].get<int>(), p["outfit_updates_per_s"].get<double>(),
                  p["outfit_phase_seconds"].get<double>(), p["outfit_median_frame_ms"].get<double>(),
                  p["outfit_fps_median"].get<double>(), p["fit_seconds"].get<double>(),
                  p["renderer"].get<std::string>().c_str());
    }
  });

  return [gui] {
    const bool sequence = resolve_positional(*gui);
    ui::GuiOptions opt;
    opt.frames = gui->frames;
    opt.screenshot_path = gui->screenshot;
    if (!gui->screenshot.empty() && opt.frames == 0) opt.frames = 5;
    opt.headless = gui->headless;  // run_gui: pd::Error without --frames/--screenshot
    if (!gui->size.empty()) parse_size("--window", gui->size, opt.width, opt.height);
    if (!gui->no_state) opt.state_file = ui::default_state_file();
    opt.session_dir = gui->session;
    opt.dataset_dir = gui->dataset;
    opt.appearance = gui->appearance;
    opt.configure = [gui, sequence](ui::AppState& s) {
      if (!gui->pose.empty()) ui::apply_preset(s, gui->pose);  // unknown name: pd::Error, exit 1
      if (sequence) {  // a bad file: the error modal, the app stays open
        s.current_step = ui::Step::PoseShape;
        if (ui::guarded(s, "Loading the pose sequence " + gui->file, [&] { ui::load_sequence(s, gui->file); }) &&
            gui->play)
          s.sequence.play_when_ready = true;
      }
      if (gui->show_points) s.view.show_points = true;
    };
    ui::run_gui(opt);
    return 0;
  };
}

}  // namespace pd::app
