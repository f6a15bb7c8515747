// The GUI's shared state: a plain holder of each step's state (declared with the step's
// functions in ui/<step>.h), the body and pose every step shows, and the window's own state.
// Panels (ui/panel_*.cpp) draw from and write to it; the viewport turns it into a
// render::Scene. The persisted part is saved by ui/ui_state_file.h.
#pragma once
#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/util/job.h"
#include "render/camera.h"
#include "render/layers.h"
#include "ui/appearance_run.h"
#include "ui/body.h"
#include "ui/dataset.h"
#include "ui/drape_worker.h"
#include "ui/export.h"
#include "ui/fit.h"
#include "ui/history.h"
#include "ui/keypoints_edit.h"
#include "ui/log_buffer.h"
#include "ui/mask_edit.h"
#include "ui/neural_view.h"
#include "ui/outfit.h"
#include "ui/photo.h"
#include "ui/photo_overlays.h"
#include "ui/pose.h"
#include "ui/pose_sliders.h"
#include "ui/render_run.h"
#include "ui/session.h"
#include "ui/ui_state_file.h"
#include "ui/video_timeline.h"
#include "ui/wardrobe.h"
#include "ui/workflow.h"

namespace pd::ui {

struct ViewOptions {
  bool show_body = true;
  bool show_points = false;  // the posed body's 8192 drape points (draping-network input)
  bool show_skeleton = false;
  bool color_body_by_part = false;
  render::PointColoring point_coloring = render::PointColoring::Part;
  float point_size_px = 3.0f;
  std::array<float, 3> background{0.16f, 0.17f, 0.19f};
  bool show_outfit = true;  // the draped outfit points (Outfit step)
  bool image_view = true;   // with a session image: look through the session camera (else orbit)
};

struct AppState {
  // ---- persisted (ui_state.json)
  int window_width = 1440, window_height = 900;
  std::string body_path;  // empty: the default body (assets/body/default.npz)
  BodyParams params;      // pose (axis-angle), betas, translation: the canonical values
  std::string preset = "t-pose";  // last preset applied
  ViewOptions view;
  render::OrbitCamera camera;
  Step current_step = Step::PoseShape;  // persisted by name (step_name)
  bool log_open = false;

  // ---- runtime: the body and its pose (Body, Pose & Shape steps; ui/body.h, ui/pose.h)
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

  // ---- runtime: the window
  std::map<Step, StepState> steps;
  std::string modal_title, modal_message;  // shown in the error modal when non-empty
  LogBuffer log;
  float turntable_deg_per_s = 0.0f;  // > 0: the camera orbits continuously (View panel, bench)
  float frame_ms = 0.0f;  // smoothed wall time per frame
  float frame_ms_shown = 0.0f;       // the figure on screen, refreshed twice a second (an unchanged
  double frame_ms_shown_at = -1.0;   // frame is not redrawn; a figure changing every frame would defeat that)
  std::string gl_renderer;
  bool quit = false;
  bool show_about = false, show_help = false, show_open_body = false;
  std::string save_view_path;  // set by an action: the viewport writes itself there next frame
  struct RenderRequest { std::string path; int width = 0, height = 0; };
  RenderRequest render_request;  // offscreen render of the current view at a given size
  std::string state_file;  // where persisted state goes ("" = do not persist)
  std::string autosaved_json;      // the state as last autosaved (ui_state_file.h autosave_state)
  double autosaved_at_s = -1e9;    // when the autosave last looked
  uint64_t recovery_hash = 0;      // the unsaved mask / keypoint edits as last written to recovery/
  std::string last_session_dir;    // the session open when the state was saved (reopened at launch)

  // ---- the steps' states
  OutfitState outfit;       // Outfit step (code persisted)
  EditHistory history;      // one undo/redo over pose, shape, code, mask, keypoints (ui/history.h)
  SemanticSliderState semantic;  // Outfit step: longer / wider / looser / longer sleeves
  WardrobeState wardrobe;   // Outfit step: outfits kept as assets (folder persisted)
  DatasetBrowser dataset;   // Dataset step (folder persisted)
  PhotoOverlays overlays;   // the image view: photo, mask and keypoints shown (overlay options persisted)
  SessionView session;      // the opened fit session (--session DIR, or the end of a fit)
  VideoTimeline video;      // the opened session's video, when it is one (fit-video)
  FitRun fit;               // Input step: fit a photo
  PhotoInputs photo;        // Input step: the photo being fitted
  MaskEdit mask_edit;       // Mask step: its cloth mask being edited
  KeypointsEdit keypoints_edit;  // Keypoints step: its keypoints being edited
  SequencePlayback sequence;  // Pose & Shape step: a pose sequence played on the body
  ExportRun exporter;       // Export step
  RenderRun render;         // Render step: still / turntable / pose-sequence render as a job
  AppearanceRun appearance; // Appearance step: capture the session's look as a job
  NeuralView neural;        // the live neural render of an appearance file (View panel, Render step)
  DrapeWorker drape_worker; // declared last: its thread stops before the state above goes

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

}  // namespace pd::ui
