// The GUI: Dear ImGui panels around the 3D viewport in a GLFW window (or headless on EGL).
// The same loop (ui/frame_loop.h) serves the interactive app, `--screenshot/--frames`, the GUI
// tests (a few frames, image handed back) and `bench viewport`.
#pragma once
#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include "render/image.h"

namespace pd::ui {

struct AppState;
class Viewport;

struct GuiOptions {
  int frames = 0;               // > 0: render this many frames once the body is ready, then exit
  std::string screenshot_path;  // with frames: write the window after the last frame (PNG)
  std::function<void(const render::RgbaImage&)> on_screenshot;  // with frames: the window after the last frame
  int width = 0, height = 0;    // > 0: window size (else the saved one)
  bool vsync = true;
  bool visible = true;
  bool frame_cache = true;      // keep the viewport's last frame and re-render only on change
  bool skip_unchanged = true;   // a frame that would draw the same pixels as the one on screen is not drawn
  bool app_pacing = false;      // frames mode: pace the frames as the interactive app does (wait for
                                // input until the next frame is due) instead of drawing back to back
  bool headless = false;        // EGL surfaceless + an offscreen framebuffer instead of a GLFW window: no X
                                // needed, no input (needs frames > 0; the viewport's frame cache is off)

  std::string state_file;       // UI state JSON loaded at start and saved at exit; "" = none
  std::function<void(AppState&)> configure;  // applied after the state is loaded (tests, bench)
  double body_timeout_s = 120;  // frames mode: stop waiting for the body (and the first drape) after this
  std::string session_dir;      // open this fit session at start (`--session DIR`); errors go to the modal
  std::string dataset_dir;      // open this garment dataset in the Dataset step (`--dataset DIR`)
  std::string appearance;       // open this appearance file (`--appearance FILE`): the live neural render
  // Called at the start of every counted frame (index from 0), before the UI (tests, benches: "drag" a slider).
  std::function<void(AppState&, int frame)> on_frame;
  // Called after the last frame with the final state and the viewport (tests inspect the scene layers).
  std::function<void(AppState&, Viewport&)> on_exit;
};

struct GuiResult {
  std::vector<double> frame_ms;  // wall time of each counted frame (input, UI, viewport, swap)
  std::vector<double> cpu_ms;    // process CPU time of each counted frame, all threads (llvmpipe's too)
  std::string renderer;          // GL_RENDERER
  int framebuffer_width = 0, framebuffer_height = 0;
  bool body_loaded = false;
  int body_vertices = 0, points = 0;
  int paced_waits = 0;           // counted frames before which the loop waited for input (pacing)
  std::vector<char> rendered;    // per counted frame: 1 = drawn and swapped, 0 = skipped (same pixels)
  int rendered_frames() const { return static_cast<int>(std::count(rendered.begin(), rendered.end(), 1)); }
};

// A hash of everything ImGui will draw this frame (vertices, indices, commands, clip rects,
// textures) and the framebuffer size: equal hashes draw equal pixels (ImGui's only texture,
// the font atlas, does not change while the app runs).
uint64_t imgui_frame_hash(int fb_width, int fb_height);

// The paced loop's wait for input before the next frame, given the time since the last frame
// began: the rest of the period (1/20 s with nothing happening, 1/40 s while background work
// runs), 0 = draw now.
double frame_wait_seconds(bool background, double since_frame_start_s);

// Loads the UI state, opens the context (window or headless), runs the frame loop until the window
// closes (or `frames` frames), saves the state. Throws pd::Error when no window / EGL context opens.
GuiResult run_gui(const GuiOptions& options);

// `pointdrape bench viewport`: the real window at width x height with the body
// and its 8192 drape points, vsync off, `frames` timed frames after `warmup`.
// Returns one JSON object (fps, median/mean/p95 frame ms, CPU ms per frame, load average,
// renderer, sizes). On a loaded machine wall time overstates the cost: the CPU time per frame
// bounds the frame rate an idle machine would reach (idle_fps_lower_bound / _upper_bound).
std::string bench_viewport_json(int width = 1280, int height = 720, int frames = 300, int warmup = 30);

// `pointdrape bench outfit-panel`: the Outfit step with code slider z0 moved every frame (as a
// user dragging it), vsync off. Returns one JSON object: the frame statistics of bench viewport
// plus drapes finished, requests superseded (coalesced), drapes/s over the timed frames, the
// sustained ms per back-to-back drape and the last drape's ms. `any_body`: load the model
// without the body-fingerprint check. `fps_cap` > 0 paces the frames as a display's refresh would
// (xvfb has no vsync; an unpaced UI competes with the drape thread for the CPU).
std::string bench_outfit_panel_json(int width = 1280, int height = 720, int frames = 300, int warmup = 30,
                                    bool any_body = false, double fps_cap = 0.0);

// `pointdrape bench fit-live`: the Input step fits the bundled sample (body fit, then the outfit
// fit with `outfit_config`, default the full schedule) as the GUI does, frames paced at `fps_cap`,
// or with `app_pacing` as the interactive app paces them (fps_cap then ignored).
// Returns one JSON object: frame statistics while the outfit code is being fitted, the outfit
// cloud updates shown and their rate over that phase, the frames drawn (not skipped as
// unchanged), and the fit's seconds. `skip_unchanged` = GuiOptions::skip_unchanged (false: every
// frame is drawn, for comparison).
std::string bench_fit_live_json(int width = 1280, int height = 720, double fps_cap = 60.0,
                                const std::string& outfit_config = "", bool app_pacing = false,
                                bool skip_unchanged = true);

// `pointdrape bench neural-view`: the live neural render (ui/neural_view.h) of `appearance` (""
// = a look made from the shipped renderer prior, same cost) in the Pose & Shape step, the left
// shoulder slider moved every frame (as a user dragging it: every frame re-drapes and re-renders).
// `side` > 0 fixes the render's long side (no adaptation), 0 lets it adapt. Timed from the first
// neural image on. `serial`: one request at a time through both stages (no drape overlapping a
// render), the comparison for the pipeline. Returns one JSON object: the frame statistics, neural
// renders finished per second, their size and milliseconds (drape, render).
std::string bench_neural_view_json(int width = 1280, int height = 720, int frames = 300, int warmup = 30,
                                   const std::string& appearance = "", int side = 256, double fps_cap = 60.0,
                                   bool serial = false);

}  // namespace pd::ui
