// The GUI's shared state: what every panel reads and edits. Panels (one file
// each, ui/panel_*.cpp) draw from and write to AppState; the viewport turns it
// into a render::Scene. The persisted part is saved as JSON in pd::state_dir().
#pragma once
#include <array>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/util/job.h"
#include "core/util/log.h"
#include "render/camera.h"
#include "render/layers.h"

namespace pd::ui {

// State of a workflow step (left panel), as DESIGN.md describes.
enum class StepState { NotStarted, Running, Done, Stale };

struct ViewOptions {
  bool show_body = true;
  bool show_points = false;  // the posed body's 8192 drape points (draping-network input)
  bool show_skeleton = false;
  bool color_body_by_part = false;
  render::PointColoring point_coloring = render::PointColoring::Part;
  float point_size_px = 3.0f;
  std::array<float, 3> background{0.16f, 0.17f, 0.19f};
};

struct LogLine {
  LogLevel level;
  std::string text;
};

// Thread-safe ring of log lines (jobs log from worker threads).
class LogBuffer {
 public:
  void add(LogLevel level, const std::string& text);
  std::vector<LogLine> lines() const;
  LogLine last() const;
  size_t count() const;
  void clear();

 private:
  mutable std::mutex mutex_;
  std::deque<LogLine> lines_;
  size_t total_ = 0;
};

struct AppState {
  // ---- persisted (ui_state.json)
  int window_width = 1440, window_height = 900;
  std::string body_path;  // empty: the default body (assets/body/default.npz)
  BodyParams params;      // pose (axis-angle), betas, translation: the canonical values
  std::string preset = "t-pose";  // last preset applied
  ViewOptions view;
  render::OrbitCamera camera;
  int current_step = 6;  // index into workflow_steps(); 6 = "Pose & Shape"
  bool log_open = false;

  // ---- runtime
  std::array<float, 72> pose_euler_deg{};  // what the pose sliders show: XYZ Euler angles per joint
  std::shared_ptr<const Body> body;
  std::string loaded_body_path;  // path `body` was loaded from
  Snapshot<std::shared_ptr<const Body>> body_slot;  // declared before body_job: outlives its thread
  Job body_job;                  // loads a body file off the UI thread
  bool body_job_reported = true;  // the last load's end was handled
  unsigned long body_generation = 0;
  bool pose_dirty = true;   // params changed: re-pose the body
  bool frame_camera = true; // place the camera around the body on the next frame
  PosedBody posed;
  unsigned long pose_version = 0;  // incremented whenever `posed` changes
  std::vector<float> drape_points;  // 8192*3 of the posed body
  std::vector<int> drape_parts;     // 8192 part labels
  std::map<std::string, StepState> steps;
  std::string modal_title, modal_message;  // shown in the error modal when non-empty
  LogBuffer log;
  float turntable_deg_per_s = 0.0f;  // > 0: the camera orbits continuously (View panel, bench)
  float frame_ms = 0.0f;  // smoothed CPU time per frame
  std::string gl_renderer;
  bool quit = false;
  bool show_about = false, show_help = false, show_open_body = false;
  std::string save_view_path;  // set by an action: the viewport writes itself there next frame
  struct RenderRequest { std::string path; int width = 0, height = 0; };
  RenderRequest render_request;  // offscreen render of the current view at a given size
  std::string state_file;  // where persisted state goes ("" = do not persist)

  AppState() = default;
  AppState(const AppState&) = delete;
  AppState& operator=(const AppState&) = delete;
};

// Sets the error modal from an exception caught in `action`.
void report_error(AppState& s, const std::string& action, const std::string& what);

// Runs a UI action; any exception becomes the error modal (the session stays intact).
template <class F>
bool guarded(AppState& s, const std::string& action, F&& f) {
  try {
    f();
    return true;
  } catch (const std::exception& e) {
    report_error(s, action, e.what());
  } catch (...) {
    report_error(s, action, "unknown error");
  }
  return false;
}

// Pose sliders <-> axis-angle. Euler XYZ in degrees, R = Rx(a) Ry(b) Rz(c), parent frame.
std::array<float, 3> axis_angle_to_euler_deg(const std::array<float, 3>& aa);
std::array<float, 3> euler_deg_to_axis_angle(const std::array<float, 3>& euler);
void sync_euler_from_params(AppState& s);         // after params.pose changed (preset, load)
void set_joint_euler(AppState& s, int joint, const std::array<float, 3>& euler_deg);

// Applies a named preset (pd::pose_preset) to the pose; keeps betas.
void apply_preset(AppState& s, const std::string& name);
void reset_pose(AppState& s);

// Starts loading `path` ("" = default body) on a worker thread; the UI picks it up.
void request_body(AppState& s, const std::string& path);
// Takes a finished body load, if any; re-poses when needed. Call once per frame.
void update_body(AppState& s);

// Persisted state <-> JSON text. from_json ignores unknown keys and keeps
// defaults for missing or malformed ones (and says which in the log).
std::string state_to_json(const AppState& s);
void state_from_json(AppState& s, const std::string& json_text);
void save_state(const AppState& s);  // atomic; no-op when s.state_file is empty
void load_state(AppState& s);        // missing file: defaults; bad file: defaults + warning

std::string default_state_file();  // pd::state_dir()/ui_state.json

}  // namespace pd::ui
